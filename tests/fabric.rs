//! The fabric of a packing measured on a lattice whose answer is known by counting: bricks
//! lying flat in rows on a floor, each pressed 1 um into its neighbours and the floor.

mod common;
use talus_core::geometry::mass::rounded_box_volume;
use talus_report::fabric::{fabric, FabricOptions};

/// Overlap of neighbouring bricks and of the bottom layer with the floor (m).
const DIP: f64 = 1e-6;
/// Lattice counts along x (the bricks' long axis), y (up, their short axis) and z.
const N: [usize; 3] = [4, 2, 3];
/// Outer size of a brick once laid flat: 31 mm along x, 8 mm up, 15 mm along z.
const OUTER: [f64; 3] = [0.031, 0.008, 0.015];

fn packing() -> talus_core::snapshot::Snapshot {
    let text = format!(
        "Scenario(name: \"rows\", dt: 1e-5, duration: 1e-5, output_interval: 1e-5,
            materials: [(name: \"clay\", density: 1700.0), (name: \"forex\")],
            shapes: {{\"brick\": RoundedBox(size: (0.031, 0.015, 0.008), radius: 0.001),
                      \"board\": Board(length: 1.0, width: 1.0, radius: 0.001)}},
            supports: [(name: \"floor\", shape: \"board\", material: \"forex\", position: (0.0, -0.001, 0.0))],
            bodies: [Lattice(shape: \"brick\", material: \"clay\", origin: (0.0, {y0}, 0.0),
                spacing: ({sx}, {sy}, {sz}), counts: ({nx}, {ny}, {nz}),
                orientation: AxisAngle(axis: (1.0, 0.0, 0.0), degrees: -90.0))],
            contacts: [
                (materials: (\"clay\", \"forex\"), law: \"bilinear\", params: (kn: 1e5, en2: 0.5, kt_over_kn: 0.4, mu: 0.5)),
                (materials: (\"clay\", \"clay\"), law: \"bilinear\", params: (kn: 1e5, en2: 0.5, kt_over_kn: 0.4, mu: 0.5)),
            ])",
        y0 = OUTER[1] / 2.0 - DIP,
        sx = OUTER[0] - DIP,
        sy = OUTER[1] - DIP,
        sz = OUTER[2] - DIP,
        nx = N[0],
        ny = N[1],
        nz = N[2],
    );
    talus_plugins::link();
    let loaded = talus_scenario::parse(&text, std::path::Path::new("rows.ron")).unwrap();
    let mut built = loaded.build().unwrap();
    built.sim.advance(1, &mut []);
    built.sim.snapshot()
}

#[test]
fn bricks_in_rows_have_the_fabric_one_counts() {
    let snap = packing();
    let layer = OUTER[1] - DIP;
    let f = fabric(
        &snap,
        &FabricOptions {
            slope_deg: 0.0,
            slice_m: layer,
            samples: 10,
        },
    )
    .unwrap();
    let [nx, ny, nz] = N;
    assert_eq!(f.bodies, nx * ny * nz);
    // Every long axis along x, every short axis up: the tensors are exact projectors.
    assert!(
        (f.long_axis_tensor[0][0] - 1.0).abs() < 1e-12,
        "{:?}",
        f.long_axis_tensor
    );
    assert!(
        (f.short_axis_tensor[1][1] - 1.0).abs() < 1e-12,
        "{:?}",
        f.short_axis_tensor
    );
    assert!(
        (f.long_axis_azimuth[0] - 1.0).abs() < 1e-12 && (f.short_axis_tilt[0] - 1.0).abs() < 1e-12
    );
    // Each brick touches its lattice neighbours: (nx-1) ny nz + nx (ny-1) nz + nx ny (nz-1)
    // pairs; the bottom layer touches the floor.
    let pairs = (nx - 1) * ny * nz + nx * (ny - 1) * nz + nx * ny * (nz - 1);
    let n = (nx * ny * nz) as f64;
    assert!(
        (f.coordination - 2.0 * pairs as f64 / n).abs() < 1e-12,
        "Z = {}",
        f.coordination
    );
    assert!((f.support_contacts - (nx * nz) as f64 / n).abs() < 1e-12);
    assert_eq!(f.rattlers, 0.0);
    // Footprint: the lattice's outer rectangle; each slice one layer of bricks, so its solid
    // fraction is nx nz V / (footprint x layer), V the rounded box's closed-form volume. The
    // tolerance bounds the error of the integrated volume the sample points carry (resolution
    // 256: about 1e-5 relative on the brick; 64 would give 5e-4 and fail it).
    let footprint = ((nx as f64) * (OUTER[0] - DIP) + DIP) * ((nz as f64) * (OUTER[2] - DIP) + DIP);
    assert!(
        (f.footprint_m2 - footprint).abs() < 1e-12 * footprint.max(1.0),
        "{}",
        f.footprint_m2
    );
    let v = rounded_box_volume(0.029, 0.013, 0.006, 0.001);
    let want = (nx * nz) as f64 * v / (footprint * layer);
    for k in 0..ny {
        let got = f.profile_solid_fraction[k];
        assert!(
            (got / want - 1.0).abs() < 2e-4,
            "slice {k}: {got} against {want}"
        );
    }
    assert!((f.solid_volume_m3 / (n * v) - 1.0).abs() < 2e-4);
}

#[test]
fn the_slope_frame_turns_the_tensors() {
    // The same rows seen in the frame of a 30 deg slope: the long axis (x) makes 30 deg with the
    // slope line s = (cos 30, -sin 30, 0), so <l l>_ss = cos^2 30 = 0.75 and <l l>_nn = 0.25;
    // the short axis (y) makes 30 deg with the slope normal.
    let f = fabric(
        &packing(),
        &FabricOptions {
            slope_deg: 30.0,
            ..Default::default()
        },
    )
    .unwrap();
    assert!((f.long_axis_tensor[0][0] - 0.75).abs() < 1e-12);
    assert!((f.long_axis_tensor[1][1] - 0.25).abs() < 1e-12);
    assert!(
        (f.short_axis_tilt[3] - 1.0).abs() < 1e-12,
        "{:?}",
        f.short_axis_tilt
    );
}
