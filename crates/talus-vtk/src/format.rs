//! Which kind of VTK file an observer writes, chosen by a scenario parameter.

use talus_core::params::{Domain, ParamSpec};
use talus_core::Real;

/// The kind of VTK file written.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// VTK XML, arrays in binary (base64) compressed by zlib: small and fast to read.
    Xml,
    /// Legacy VTK, ASCII: readable as text, several times larger.
    LegacyAscii,
}

/// The parameter an observer declares to let a scenario ask for legacy ASCII files.
pub const FORMAT_PARAM: ParamSpec = ParamSpec {
    name: "legacy_ascii",
    unit: "1",
    meaning: "1: legacy ASCII .vtk files instead of compressed binary VTK XML (0)",
    domain: Domain {
        min: 0.0,
        min_inclusive: true,
        max: 1.0,
        max_inclusive: true,
    },
    default: Some(0.0),
};

/// zlib level: 6, zlib's own default; on a 6300-brick frame level 9 is 0.1 % smaller and 16
/// times slower.
pub(crate) const ZLIB_LEVEL: u32 = 6;

impl Format {
    /// The format named by the value of [`FORMAT_PARAM`]: 0 or 1, anything else refused.
    pub fn from_flag(flag: Real) -> Result<Format, String> {
        if flag == 0.0 {
            Ok(Format::Xml)
        } else if flag == 1.0 {
            Ok(Format::LegacyAscii)
        } else {
            Err(format!(
                "`legacy_ascii` = {flag}: expected 0 (compressed VTK XML) or 1 (legacy ASCII)"
            ))
        }
    }

    /// The file extension for a data set whose XML extension is `xml_ext` (`vtu`, `vti`).
    pub fn extension(self, xml_ext: &'static str) -> &'static str {
        match self {
            Format::Xml => xml_ext,
            Format::LegacyAscii => "vtk",
        }
    }
}
