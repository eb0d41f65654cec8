//! The peg/hole cross-sections of the paper (section 7).

use serde::{Deserialize, Serialize};

/// Cross-section of the peg and its matching chamfered hole (paper section 7).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
#[non_exhaustive]
pub enum Geometry {
    /// Circular peg, 25 mm diameter.
    Circular,
    /// Square peg, 25 mm side.
    Square,
    /// The square peg with one corner rounded to a 12.5 mm radius: not symmetric, so its
    /// orientation about z matters.
    RadiusedSquare,
}

impl Geometry {
    /// All geometries, in the paper's order.
    pub const ALL: [Geometry; 3] = [Geometry::Circular, Geometry::Square, Geometry::RadiusedSquare];

    /// The kebab-case name used on the command line and in files.
    pub fn name(self) -> &'static str {
        match self {
            Geometry::Circular => "circular",
            Geometry::Square => "square",
            Geometry::RadiusedSquare => "radiused-square",
        }
    }
}

impl std::fmt::Display for Geometry {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Error for an unknown geometry name.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown geometry `{0}`: expected circular, square or radiused-square")]
pub struct UnknownGeometry(pub String);

impl std::str::FromStr for Geometry {
    type Err = UnknownGeometry;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Geometry::ALL.into_iter().find(|g| g.name() == s).ok_or_else(|| UnknownGeometry(s.to_string()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip() {
        for g in Geometry::ALL {
            assert_eq!(g.name().parse::<Geometry>().unwrap(), g);
        }
        assert!("triangle".parse::<Geometry>().is_err());
    }
}
