//! Contact models composed of parts ([`crate::parts`]), and the named compositions that
//! scenarios call laws (`law: "bilinear"`).
//!
//! A [`ModelSpec`] names one part per slot; its parameters are one flat map, split among the
//! parts by name ([`split_params`]): a name declared by one part goes to it; a name declared by
//! several parts with the same unit and meaning (Hertz's and Mindlin's `young`) feeds them all;
//! a name declared by several parts with different meanings is ambiguous and must be given as
//! `slot.name` (`rolling.mu`); any other name is refused.
//!
//! The composed [`ContactModel`] is a [`ContactLaw`]: the solver calls it once per sub-contact,
//! and it calls each of its parts once.

use crate::law::{conclude, ContactKinematics, ContactLaw, ContactResponse, ContactState};
use crate::params::{ParamSpec, Params};
use crate::parts::{
    self, find_part, MomentStep, NormalPart, PartInfo, RollingPart, Slot, TangentialPart,
};
use crate::Real;
use std::collections::BTreeMap;

/// The parts of a contact model, by registered name.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ModelSpec {
    /// Normal part (`bilinear`, `hertz`...).
    pub normal: String,
    /// Tangential part (`coulomb-spring`, `mindlin`).
    pub tangential: String,
    /// Rolling part, if any (`constant-torque`, `elastic-plastic`).
    pub rolling: Option<String>,
    /// Twisting part, if any (none is registered yet).
    pub twisting: Option<String>,
}

impl ModelSpec {
    /// The model's name for output: the parts joined by `+`, normal first.
    pub fn name(&self) -> String {
        let mut s = format!("{}+{}", self.normal, self.tangential);
        for p in [&self.rolling, &self.twisting].into_iter().flatten() {
            s.push('+');
            s.push_str(p);
        }
        s
    }

    /// The named parts with their slots, in step order.
    pub fn slots(&self) -> Vec<(Slot, &str)> {
        let mut v = vec![
            (Slot::Normal, self.normal.as_str()),
            (Slot::Tangential, self.tangential.as_str()),
        ];
        if let Some(r) = &self.rolling {
            v.push((Slot::Rolling, r.as_str()));
        }
        if let Some(t) = &self.twisting {
            v.push((Slot::Twisting, t.as_str()));
        }
        v
    }

    /// The parts' descriptions, in step order; an unknown part is an error.
    pub fn parts(&self) -> Result<Vec<(Slot, PartInfo)>, String> {
        self.slots()
            .into_iter()
            .map(|(slot, name)| find_part(slot, name).map(|p| (slot, p)))
            .collect()
    }

    /// Every parameter of the model once (a shared one with the slots that read it), in the
    /// order the parts declare them.
    pub fn params(&self) -> Result<Vec<(ParamSpec, Vec<Slot>)>, String> {
        let mut out: Vec<(ParamSpec, Vec<Slot>)> = Vec::new();
        for (slot, info) in self.parts()? {
            for p in info.params {
                match out.iter_mut().find(|(q, _)| same(q, p)) {
                    Some((_, slots)) => slots.push(slot),
                    None => out.push((*p, vec![slot])),
                }
            }
        }
        Ok(out)
    }

    /// The parts' default search ranges for calibration merged (a shared parameter takes the
    /// first part's range).
    pub fn search(&self) -> Result<Vec<crate::parts::SearchRange>, String> {
        let mut out: Vec<crate::parts::SearchRange> = Vec::new();
        for (_, info) in self.parts()? {
            for r in info.search {
                if !out.iter().any(|q| q.name == r.name) {
                    out.push(*r);
                }
            }
        }
        Ok(out)
    }

    /// The model a name stands for: a registered law (`bilinear`), or parts joined by `+` in
    /// slot order, normal, tangential, then an optional rolling part
    /// (`hertz+mindlin+constant-torque`), as [`ModelSpec::name`] writes them. Unknown parts are
    /// errors.
    pub fn named(name: &str) -> Result<ModelSpec, String> {
        if !name.contains('+') {
            return Ok(crate::law::find_law(name)?.spec());
        }
        let parts: Vec<&str> = name.split('+').map(str::trim).collect();
        let spec = match parts[..] {
            [n, t] => ModelSpec {
                normal: n.into(),
                tangential: t.into(),
                rolling: None,
                twisting: None,
            },
            [n, t, r] => ModelSpec {
                normal: n.into(),
                tangential: t.into(),
                rolling: Some(r.into()),
                twisting: None,
            },
            _ => {
                return Err(format!(
                    "`{name}`: a composition is normal+tangential or normal+tangential+rolling"
                ))
            }
        };
        spec.parts()?;
        Ok(spec)
    }

    /// The parts' example parameters merged (a shared one takes the first part's value).
    pub fn example_params(&self) -> Result<BTreeMap<String, Real>, String> {
        let mut out = BTreeMap::new();
        for (_, info) in self.parts()? {
            for (k, v) in info.example {
                out.entry(k.to_string()).or_insert(*v);
            }
        }
        Ok(out)
    }
}

/// Whether two declarations are one shared parameter: same name, unit and meaning.
fn same(a: &ParamSpec, b: &ParamSpec) -> bool {
    a.name == b.name && a.unit == b.unit && a.meaning == b.meaning
}

/// Splits a model's flat parameter map among its parts (see the module's documentation): one
/// map per slot of `spec.slots()`, in that order.
pub fn split_params(
    spec: &ModelSpec,
    given: &BTreeMap<String, Real>,
) -> Result<Vec<BTreeMap<String, Real>>, String> {
    let parts = spec.parts()?;
    let mut out = vec![BTreeMap::new(); parts.len()];
    let declared = |slot: Option<Slot>, name: &str| -> Vec<usize> {
        parts
            .iter()
            .enumerate()
            .filter(|(_, (s, info))| {
                slot.is_none_or(|x| x == *s) && info.params.iter().any(|p| p.name == name)
            })
            .map(|(k, _)| k)
            .collect()
    };
    for (key, value) in given {
        let (slot, name) = match key.split_once('.') {
            Some((s, n)) => match Slot::ALL.iter().find(|x| x.name() == s) {
                Some(x) => (Some(*x), n),
                None => return Err(format!("unknown parameter `{key}`: `{s}` is not a slot")),
            },
            None => (None, key.as_str()),
        };
        let at = declared(slot, name);
        if at.is_empty() {
            let known: Vec<String> = spec
                .params()?
                .iter()
                .map(|(p, _)| p.name.to_string())
                .collect();
            return Err(format!(
                "unknown parameter `{key}`; expected one of: {}",
                known.join(", ")
            ));
        }
        let spec_of = |k: usize| {
            parts[k]
                .1
                .params
                .iter()
                .find(|p| p.name == name)
                .expect("declared")
        };
        if let Some(&other) = at.iter().find(|&&k| !same(spec_of(k), spec_of(at[0]))) {
            let (a, b) = (&parts[at[0]], &parts[other]);
            return Err(format!(
                "parameter `{key}` is ambiguous: the {} part `{}` reads it as {} ({}) and the \
                 {} part `{}` as {} ({}); give it inside `{}: (...)` or `{}: (...)`",
                a.0.name(),
                a.1.name,
                spec_of(at[0]).meaning,
                spec_of(at[0]).unit,
                b.0.name(),
                b.1.name,
                spec_of(other).meaning,
                spec_of(other).unit,
                a.0.name(),
                b.0.name()
            ));
        }
        for k in at {
            out[k].insert(name.to_string(), *value);
        }
    }
    Ok(out)
}

/// A contact model: one part per slot, called in order once per sub-contact and step.
#[derive(Debug)]
pub struct ContactModel {
    normal: Box<dyn NormalPart>,
    tangential: Box<dyn TangentialPart>,
    rolling: Option<Box<dyn RollingPart>>,
}

impl ContactModel {
    /// The model of these parts (a rolling part optional).
    pub fn new(
        normal: Box<dyn NormalPart>,
        tangential: Box<dyn TangentialPart>,
        rolling: Option<Box<dyn RollingPart>>,
    ) -> Self {
        ContactModel {
            normal,
            tangential,
            rolling,
        }
    }

    /// Builds the model `spec` from its flat parameter map (checked part by part).
    pub fn build(spec: &ModelSpec, given: &BTreeMap<String, Real>) -> Result<Self, String> {
        let split = split_params(spec, given)?;
        let (mut normal, mut tangential, mut rolling) = (None, None, None);
        for ((slot, info), values) in spec.parts()?.into_iter().zip(&split) {
            let what = format!("{} part `{}`", slot.name(), info.name);
            let p = Params::check(info.params, values).map_err(|e| format!("{what}: {e}"))?;
            let fail = |e: String| format!("{what}: {e}");
            match slot {
                Slot::Normal => normal = Some(parts::build_normal(info.name, &p).map_err(fail)?),
                Slot::Tangential => {
                    tangential = Some(parts::build_tangential(info.name, &p).map_err(fail)?)
                }
                Slot::Rolling => rolling = Some(parts::build_rolling(info.name, &p).map_err(fail)?),
                // `find_part` has refused every twisting part already.
                Slot::Twisting => unreachable!("no twisting part is registered"),
            }
        }
        Ok(ContactModel {
            normal: normal.expect("a model has a normal part"),
            tangential: tangential.expect("a model has a tangential part"),
            rolling,
        })
    }
}

impl ContactLaw for ContactModel {
    #[inline]
    fn respond(&self, kin: &ContactKinematics, st: &mut ContactState) -> ContactResponse {
        let n = self.normal.step(kin, st);
        let t = self.tangential.step(kin, st, &n);
        let Some(rolling) = &self.rolling else {
            return conclude(kin, st, n, t);
        };
        let m: MomentStep = rolling.step(kin, st, &n);
        let mut r = conclude(kin, st, n, t);
        st.rolling_moment = m.moment;
        st.stored_rolling = m.stored;
        r.moment = m.moment;
        r.dissipated_rolling = m.dissipated;
        r
    }

    /// The larger of the normal part's bound and the tangential part's, the latter inflated by
    /// the normal part's damping (N/m).
    fn max_stiffness(&self) -> Real {
        let tangential = self
            .tangential
            .max_stiffness(self.normal.reference_stiffness())
            * self.normal.damping_factor();
        self.normal.max_stiffness().max(tangential)
    }

    fn predicted_restitution(&self, effective_mass: Real, impact_speed: Real) -> Option<Real> {
        self.normal
            .predicted_restitution(effective_mass, impact_speed)
    }

    fn friction_coefficient(&self) -> Option<Real> {
        self.tangential.friction_coefficient()
    }

    fn has_moment(&self) -> bool {
        self.rolling.is_some()
    }

    fn rolling_coefficient(&self) -> Option<Real> {
        self.rolling.as_ref().and_then(|r| r.rolling_coefficient())
    }
}

/// A named composition of parts, as registered by a plugin: what a scenario calls a law
/// (`law: "bilinear"`).
pub struct ContactLawPlugin {
    /// Name used in scenarios.
    pub name: &'static str,
    /// The crate that registers it: `origin: talus_core::origin!()`.
    pub origin: crate::registry::Origin,
    /// One line on what the law is, with its reference.
    pub summary: &'static str,
    /// Normal part.
    pub normal: &'static str,
    /// Tangential part.
    pub tangential: &'static str,
    /// Rolling part, if any.
    pub rolling: Option<&'static str>,
}

impl ContactLawPlugin {
    /// The composition as a model specification.
    pub fn spec(&self) -> ModelSpec {
        ModelSpec {
            normal: self.normal.to_string(),
            tangential: self.tangential.to_string(),
            rolling: self.rolling.map(str::to_string),
            twisting: None,
        }
    }

    /// Its parameters (each shared one once), in SI units.
    pub fn params(&self) -> Result<Vec<ParamSpec>, String> {
        Ok(self.spec().params()?.into_iter().map(|(p, _)| p).collect())
    }

    /// Its parts' example parameters merged, ready for [`build_law`]: what the conformance
    /// suite (`tests/law_conformance.rs`) runs every registered law with.
    pub fn example_params(&self) -> BTreeMap<String, Real> {
        self.spec().example_params().unwrap_or_default()
    }
}

inventory::collect!(ContactLawPlugin);

/// Every registered law (named composition), sorted by name, or the error that names the
/// crates of a name registered twice. Read once and cached.
pub fn contact_laws() -> Result<&'static [&'static ContactLawPlugin], String> {
    static LAWS: std::sync::OnceLock<Result<Vec<&'static ContactLawPlugin>, String>> =
        std::sync::OnceLock::new();
    LAWS.get_or_init(|| {
        crate::registry::sorted_unique(
            "contact law",
            inventory::iter::<ContactLawPlugin>,
            |p| p.name,
            |p| p.origin,
        )
    })
    .as_deref()
    .map_err(Clone::clone)
}

/// The registered law called `name`, or an error that lists the known ones.
pub fn find_law(name: &str) -> Result<&'static ContactLawPlugin, String> {
    let laws = contact_laws()?;
    laws.iter()
        .find(|p| p.name == name)
        .copied()
        .ok_or_else(|| {
            let known: Vec<_> = laws.iter().map(|p| p.name).collect();
            format!(
                "unknown contact law `{name}`; known laws: {}",
                known.join(", ")
            )
        })
}

/// Builds the law `name` (registered, or a composition `normal+tangential[+rolling]`, see
/// [`ModelSpec::named`]) from raw parameter values: splits and checks the values, builds its
/// parts.
pub fn build_law(
    name: &str,
    given: &BTreeMap<String, Real>,
) -> Result<Box<dyn ContactLaw>, String> {
    build_model(&ModelSpec::named(name)?, given).map_err(|e| format!("law `{name}`: {e}"))
}

/// Builds the model `spec` from raw parameter values.
pub fn build_model(
    spec: &ModelSpec,
    given: &BTreeMap<String, Real>,
) -> Result<Box<dyn ContactLaw>, String> {
    Ok(Box::new(ContactModel::build(spec, given)?))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::law::tangential::{CoulombSpring, MU};
    use crate::law::NormalStep;
    use crate::params::Domain;
    use crate::parts::{MomentStep, NormalPartPlugin, RollingPartPlugin};

    /// A normal part for these tests only: a linear spring.
    #[derive(Debug)]
    struct Spring(Real);

    impl NormalPart for Spring {
        fn step(&self, kin: &ContactKinematics, _: &ContactState) -> NormalStep {
            NormalStep {
                force: self.0 * kin.overlap,
                stored: 0.5 * self.0 * kin.overlap * kin.overlap,
                extra: [0.0; 2],
                stiffness: self.0,
            }
        }
        fn max_stiffness(&self) -> Real {
            self.0
        }
        fn reference_stiffness(&self) -> Real {
            self.0
        }
    }

    /// A rolling part for these tests only, declaring `mu` with another meaning than the
    /// friction coefficient, and the friction coefficient itself under `mu` too (shared).
    #[derive(Debug)]
    struct Idle;

    impl RollingPart for Idle {
        fn step(&self, _: &ContactKinematics, _: &ContactState, _: &NormalStep) -> MomentStep {
            MomentStep::default()
        }
    }

    inventory::submit! {
        NormalPartPlugin {
            info: PartInfo {
                name: "test-spring",
                origin: crate::origin!(),
                summary: "linear spring (unit tests of the model)",
                params: &[ParamSpec {
                    name: "kn",
                    unit: "N/m",
                    meaning: "stiffness",
                    domain: Domain::POSITIVE,
                    default: None,
                }],
                example: &[("kn", 1e5)],
                search: &[],
            },
            build: |p| Ok(Box::new(Spring(p.get("kn")))),
        }
    }

    inventory::submit! {
        RollingPartPlugin {
            info: PartInfo {
                name: "test-ambiguous",
                origin: crate::origin!(),
                summary: "declares `mu` as something else (unit tests of the model)",
                params: &[ParamSpec {
                    name: "mu",
                    unit: "N m",
                    meaning: "not a friction coefficient",
                    domain: Domain::NON_NEGATIVE,
                    default: None,
                }],
                example: &[],
                search: &[],
            },
            build: |_| Ok(Box::new(Idle)),
        }
    }

    inventory::submit! {
        RollingPartPlugin {
            info: PartInfo {
                name: "test-shared",
                origin: crate::origin!(),
                summary: "declares the friction coefficient too (unit tests of the model)",
                params: &[MU],
                example: &[],
                search: &[],
            },
            build: |_| Ok(Box::new(Idle)),
        }
    }

    fn spec(rolling: &str) -> ModelSpec {
        ModelSpec {
            normal: "test-spring".into(),
            tangential: "coulomb-spring".into(),
            rolling: Some(rolling.into()),
            twisting: None,
        }
    }

    fn given(kv: &[(&str, Real)]) -> BTreeMap<String, Real> {
        kv.iter().map(|(k, v)| (k.to_string(), *v)).collect()
    }

    /// A name two parts declare with the same unit and meaning feeds both; one they declare
    /// differently is refused unless written `slot.name`; unknown names and slots are refused.
    #[test]
    fn parameters_are_split_among_the_parts() {
        let base = [("kn", 1e5), ("kt_over_kn", 0.4)];
        let split = split_params(
            &spec("test-shared"),
            &given(&[base[0], base[1], ("mu", 0.5)]),
        );
        let split = split.unwrap();
        assert_eq!(split[1].get("mu"), Some(&0.5));
        assert_eq!(split[2].get("mu"), Some(&0.5));

        let ambiguous = given(&[base[0], base[1], ("mu", 0.5)]);
        let e = split_params(&spec("test-ambiguous"), &ambiguous).unwrap_err();
        assert!(
            e.contains("`mu` is ambiguous") && e.contains("rolling: (...)"),
            "{e}"
        );
        let qualified = given(&[
            base[0],
            base[1],
            ("tangential.mu", 0.5),
            ("rolling.mu", 2.0),
        ]);
        let split = split_params(&spec("test-ambiguous"), &qualified).unwrap();
        assert_eq!(split[1].get("mu"), Some(&0.5));
        assert_eq!(split[2].get("mu"), Some(&2.0));
        assert!(ContactModel::build(&spec("test-ambiguous"), &qualified).is_ok());

        let e = split_params(&spec("test-shared"), &given(&[("kn", 1.0), ("nu", 1.0)]));
        assert!(e.unwrap_err().contains("unknown parameter `nu`"));
        let e = split_params(&spec("test-shared"), &given(&[("bogus.kn", 1.0)]));
        assert!(e.unwrap_err().contains("`bogus` is not a slot"));
    }

    /// The composed model adds the parts' forces and books each part's energy: with a linear
    /// spring and the Coulomb spring, a head-on load is elastic and the state is the parts'.
    #[test]
    fn the_model_calls_each_part_once_and_books_their_energy() {
        let model = ContactModel::new(
            Box::new(Spring(1e5)),
            Box::new(CoulombSpring {
                kt_over_kn: 0.4,
                mu: 0.5,
            }),
            None,
        );
        let mut st = ContactState::default();
        let r = model.respond(&ContactKinematics::head_on(1e-6, -0.1), &mut st);
        // 1e5 N/m x 1 um, to rounding.
        assert!((r.force.y - 0.1).abs() < 1e-15 && st.normal_force == r.force.y);
        assert!((st.stored_normal - 0.5 * 1e5 * 1e-12).abs() < 1e-22);
        // Trapezoid work 0.05 N x 1 um minus the 0.05 uJ stored: nothing dissipated.
        assert!(r.dissipated_normal.abs() < 1e-21, "{}", r.dissipated_normal);
        assert_eq!(model.max_stiffness(), 1e5);
        assert!(!model.has_moment());
        assert_eq!(model.friction_coefficient(), Some(0.5));
    }
}
