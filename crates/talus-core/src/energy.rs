//! The energy budget: where the initial potential energy went.
//!
//! At every step the solver adds each sub-contact's dissipation to a ledger indexed by the pair of
//! materials in contact and by mechanism (normal, friction, rolling). The [`EnergyBudget`] of a moment is
//! the potential and kinetic energy of the bodies, the elastic energy stored in the contacts, and
//! the ledger's totals; with a consistent law and integrator their sum stays constant.

use crate::Real;
use serde::Serialize;

/// Dissipation mechanisms.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mechanism {
    /// Work lost in the normal direction (impacts, the unloading of the normal law).
    Normal = 0,
    /// Work lost by Coulomb sliding (and tangential springs released when a contact opens).
    Friction = 1,
    /// Work lost by rolling resistance (and rolling springs released when a contact opens).
    Rolling = 2,
}

/// Cumulative dissipated energy (J) per unordered pair of materials and per mechanism.
#[derive(Clone, Debug, PartialEq, Serialize, serde::Deserialize)]
pub struct EnergyLedger {
    materials: usize,
    /// Row-major `materials x materials`, only `a <= b` used; each entry [normal, friction].
    dissipated: Vec<[Real; 2]>,
    /// Rolling dissipation per class, in the same order; empty until a rolling part books
    /// something (checkpoints written before rolling parts existed have none).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    rolling: Vec<Real>,
}

impl EnergyLedger {
    /// An empty ledger for `materials` materials.
    pub fn new(materials: usize) -> Self {
        EnergyLedger {
            materials,
            dissipated: vec![[0.0; 2]; materials * materials],
            rolling: Vec::new(),
        }
    }

    /// Index of the unordered material pair `(a, b)`: the pair's class.
    pub fn class(&self, a: u16, b: u16) -> usize {
        let (a, b) = (a.min(b) as usize, a.max(b) as usize);
        a * self.materials + b
    }

    /// Number of class slots (some unused: only `a <= b` pairs are classes).
    pub fn class_count(&self) -> usize {
        self.dissipated.len()
    }

    /// Adds `joules` dissipated by `mechanism` in class `class`.
    pub fn add(&mut self, class: usize, mechanism: Mechanism, joules: Real) {
        match mechanism {
            Mechanism::Rolling => {
                if joules != 0.0 {
                    self.rolling_mut()[class] += joules;
                }
            }
            _ => self.dissipated[class][mechanism as usize] += joules,
        }
    }

    /// The rolling column, made as long as the others.
    fn rolling_mut(&mut self) -> &mut [Real] {
        self.rolling.resize(self.dissipated.len(), 0.0);
        &mut self.rolling
    }

    /// Adds a per-class table of [normal, friction, rolling] increments, in class order.
    pub fn add_all(&mut self, increments: &[[Real; 3]]) {
        for (d, inc) in self.dissipated.iter_mut().zip(increments) {
            d[0] += inc[0];
            d[1] += inc[1];
        }
        if increments.iter().any(|inc| inc[2] != 0.0) {
            for (r, inc) in self.rolling_mut().iter_mut().zip(increments) {
                *r += inc[2];
            }
        }
    }

    /// Dissipated energy (J) of the unordered material pair `(a, b)` by `mechanism`.
    pub fn dissipated(&self, a: u16, b: u16, mechanism: Mechanism) -> Real {
        let class = self.class(a, b);
        match mechanism {
            Mechanism::Rolling => self.rolling.get(class).copied().unwrap_or(0.0),
            _ => self.dissipated[class][mechanism as usize],
        }
    }

    /// Whether any rolling dissipation was booked.
    pub fn has_rolling(&self) -> bool {
        !self.rolling.is_empty()
    }

    /// Total dissipated energy (J).
    pub fn total(&self) -> Real {
        let sliding: Real = self.dissipated.iter().map(|d| d[0] + d[1]).sum();
        if self.rolling.is_empty() {
            sliding
        } else {
            sliding + self.rolling.iter().sum::<Real>()
        }
    }

    /// Number of materials.
    pub fn materials(&self) -> usize {
        self.materials
    }

    /// Checks a ledger read from a file: sized for `materials` materials, every entry finite.
    pub fn check(&self, materials: usize) -> Result<(), String> {
        if self.materials != materials {
            return Err(format!(
                "it counts {} materials, the checkpoint names {materials}",
                self.materials
            ));
        }
        if self.dissipated.len() != materials * materials {
            return Err(format!(
                "`dissipated` has {} entries, expected {} ({materials} x {materials} material \
                 pairs)",
                self.dissipated.len(),
                materials * materials
            ));
        }
        if let Some(k) = self
            .dissipated
            .iter()
            .position(|d| !d.iter().all(|x| x.is_finite()))
        {
            let (a, b) = (k / materials, k % materials);
            return Err(format!(
                "the dissipation of material pair ({a}, {b}) is not finite: {:?}",
                self.dissipated[k]
            ));
        }
        Ok(())
    }
}

/// Dissipation of one material pair, for output.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PairDissipation {
    /// The two materials' names.
    pub materials: [String; 2],
    /// Dissipated in the normal direction (J).
    pub normal: Real,
    /// Dissipated by friction (J).
    pub friction: Real,
    /// Dissipated by rolling resistance (J); `None` (and not written) where the pair's law has
    /// no rolling part and nothing was booked.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rolling: Option<Real>,
}

impl PairDissipation {
    /// Everything this pair dissipated (J).
    pub fn total(&self) -> Real {
        match self.rolling {
            Some(r) => self.normal + self.friction + r,
            None => self.normal + self.friction,
        }
    }
}

/// The energy budget of the system at one moment (J, time in s).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct EnergyBudget {
    /// Simulated time (s).
    pub time: Real,
    /// Gravitational potential energy `-sum m g.x` of the free bodies (J), zero at the origin.
    pub potential: Real,
    /// Translational kinetic energy along world x, y, z (J).
    pub kinetic: [Real; 3],
    /// Rotational kinetic energy (J).
    pub kinetic_rotation: Real,
    /// Elastic energy stored in the active sub-contacts (J): normal, tangential and rolling.
    pub stored_elastic: Real,
    /// Cumulative dissipation per material pair (J).
    pub dissipation: Vec<PairDissipation>,
}

impl EnergyBudget {
    /// Total dissipated energy (J).
    pub fn dissipated(&self) -> Real {
        self.dissipation.iter().map(PairDissipation::total).sum()
    }
    /// Potential + kinetic + stored + dissipated (J): constant when the budget closes.
    pub fn total(&self) -> Real {
        self.potential
            + self.kinetic.iter().sum::<Real>()
            + self.kinetic_rotation
            + self.stored_elastic
            + self.dissipated()
    }
    /// Total kinetic energy (J).
    pub fn kinetic_total(&self) -> Real {
        self.kinetic.iter().sum::<Real>() + self.kinetic_rotation
    }
}
