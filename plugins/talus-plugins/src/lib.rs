//! The list of plugins built into talus. A plugin crate that no code names is dropped by the
//! linker together with its registrations: adding a plugin is one dependency line in this crate's
//! `Cargo.toml` and one line below.

/// Makes sure every plugin below is linked; call it once before reading the registries.
pub fn link() {
    talus_law_bilinear::link();
    talus_law_walton_braun::link();
    talus_law_spring_dashpot::link();
    talus_law_hertz_mindlin::link();
    talus_obs_energy::link();
    talus_obs_frames::link();
    talus_obs_slices::link();
    talus_obs_front::link();
    talus_obs_vtk::link();
    talus_obs_fields::link();
    talus_obs_impacts::link();
    talus_law_template::link();
}
