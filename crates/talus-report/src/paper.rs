//! The paper's numbers a run is compared against, and the targets.
//!
//! Source: G. Mollon, V. Richefeu, P. Villard, D. Daudon, "Assessment of Discrete Element
//! Modelling parameters for rock mass propagation" (Table 2, Figures 5, 8 and 9 and the
//! conclusion), as transcribed in the project's `reference/paper-targets.toml` (sections
//! `deposit.experiment`, `deposit.paper_simulation`, `dissipation_percent`, `timeline`); the
//! geometry of the device and the centre-of-mass distances from `reference/physics.md`.

/// The deposit measurements of Table 2.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Table2 {
    /// Deposit length L along the flow, tail on the slope included (cm).
    pub l_cm: f64,
    /// Runout R: hinge to the deposit's farthest downstream point (cm).
    pub r_cm: f64,
    /// Width W across the flow (cm).
    pub w_cm: f64,
    /// Largest thickness H (cm).
    pub h_cm: f64,
    /// Travel angle of the centre of mass phi_CM (deg).
    pub phi_cm_deg: f64,
    /// Fahrboeschung phi_ap from the top of the initial mass to the deposit's tip (deg).
    pub phi_ap_deg: f64,
}

/// Table 2, experiment of Manzella and Labiouse (2009), 40 l of bricks on a 45 deg slope.
pub const EXPERIMENT: Table2 = Table2 {
    l_cm: 93.0,
    r_cm: 84.0,
    w_cm: 140.0,
    h_cm: 7.5,
    phi_cm_deg: 40.0,
    phi_ap_deg: 32.0,
};

/// Table 2, the paper's simulation of the same release (6300 bricks).
pub const PAPER_SIMULATION: Table2 = Table2 {
    l_cm: 88.2,
    r_cm: 82.4,
    w_cm: 138.3,
    h_cm: 12.0,
    phi_cm_deg: 40.1,
    phi_ap_deg: 32.2,
};

/// Hinge to the deposit's centre of mass X_CM (cm), experiment and paper's simulation, read off
/// the paper's figure (physics.md: "about 33 cm simulated and 37 cm measured"): approximate.
pub const X_CM_CM: (f64, f64) = (37.0, 33.0);

/// Shares of the total dissipated energy over the whole event (%), in the order of
/// [`talus_obs_slices::KINDS`]: brick-support friction, brick-brick friction, brick-brick
/// normal, brick-support normal (Figure 8 and the conclusion).
pub const DISSIPATION_PERCENT: [f64; 4] = [66.2, 24.2, 8.5, 1.1];

/// Total energy dissipated in the paper's event, `M g dY_cm` (J), physics.md.
pub const DISSIPATED_TOTAL_J: f64 = 483.0;

/// End of the flow on the slope (s): the kinetic energy grows until about then (timeline).
pub const FLOW_ON_SLOPE_UNTIL_S: f64 = 0.64;
/// End of the motion (s) (timeline).
pub const MOTION_ENDS_S: f64 = 1.4;
/// Interval between the paper's snapshots of Figure 5 (s).
pub const SNAPSHOT_INTERVAL_S: f64 = 0.3;

/// The baseline's top point for phi_ap: the box's rear bottom edge (X, Y) in m (physics.md,
/// derived from the gate edge at (-1, 1) and the 0.6 m box depth along the 45 deg slope).
pub const BASELINE_TOP_POINT: [f64; 2] = [-1.424, 1.424];

/// Target of the issue on L, R and W: within this fraction of the experiment.
pub const LENGTH_TOLERANCE: f64 = 0.10;
/// Target of the issue on phi_CM and phi_ap: within this many degrees of the experiment.
pub const ANGLE_TOLERANCE_DEG: f64 = 2.0;

/// Figure 6b in words: the front slows down strongly from X = 0 to 0.2 m, little from 0.2 to
/// 0.6 m, then stops by about 0.8 m; about 2.3 m/s at the hinge (physics.md).
pub const FRONT_SHAPE: &str = "about 2.3 m/s at the hinge, a strong drop from X = 0 to 0.2 m, \
                               a plateau from 0.2 to 0.6 m, deceleration to zero near 0.8 m";
