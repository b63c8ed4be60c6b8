//! The OSM speed-filter choice of the command line (`--osm-filter`, the
//! sweep's `osm_filter`, the Monte-Carlo `--osm-variants`): `none`,
//! `default` or a cut-off in Hz, and how it sets [`MonitorParams`].

use super::{MonitorParams, OsmFilter};
use std::str::FromStr;
use thiserror::Error;

/// One OSM speed-filter setting `[A17]`, `[A20]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum OsmFilterChoice {
    /// `none`: the literal OSM (`osm_filter: none`).
    Literal,
    /// `default`: the project's set (`osm_filter: extended`) at the
    /// built-in default cut-off `osm_filter_hz`.
    Default,
    /// A cut-off `fc` [Hz] (finite, > 0): the six monitors with the OSM
    /// speed low-passed (`osm_filter: lowpass`, `osm_filter_hz = fc`).
    Lowpass(f64),
}

/// Why a string is not an [`OsmFilterChoice`].
#[derive(Debug, Clone, PartialEq, Error)]
pub enum OsmFilterChoiceError {
    /// Neither `none`, `default` nor a number.
    #[error("expected none, default or a cut-off in Hz")]
    Unknown,
    /// A number that is not finite or not > 0.
    #[error("the cut-off must be finite and > 0")]
    CutOff,
}

impl FromStr for OsmFilterChoice {
    type Err = OsmFilterChoiceError;

    /// `none`, `default` or a cut-off in Hz (finite, > 0); surrounding
    /// white space is ignored.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim() {
            "none" => Ok(Self::Literal),
            "default" => Ok(Self::Default),
            hz => {
                let f: f64 = hz.parse().map_err(|_| OsmFilterChoiceError::Unknown)?;
                if f.is_finite() && f > 0.0 {
                    Ok(Self::Lowpass(f))
                } else {
                    Err(OsmFilterChoiceError::CutOff)
                }
            }
        }
    }
}

impl OsmFilterChoice {
    /// Sets `osm_filter` (and `osm_filter_hz` [Hz] for `default`, from
    /// `defaults`, and for a cut-off) in `m`; nothing else changes.
    pub fn apply(self, m: &mut MonitorParams, defaults: &MonitorParams) {
        match self {
            Self::Literal => m.osm_filter = OsmFilter::None,
            Self::Default => {
                m.osm_filter = OsmFilter::Extended;
                m.osm_filter_hz = defaults.osm_filter_hz;
            }
            Self::Lowpass(hz) => {
                m.osm_filter = OsmFilter::Lowpass;
                m.osm_filter_hz = hz;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_spelling_parses_and_bad_ones_are_refused() {
        assert_eq!("none".parse(), Ok(OsmFilterChoice::Literal));
        assert_eq!(" default ".parse(), Ok(OsmFilterChoice::Default));
        assert_eq!("0.3".parse(), Ok(OsmFilterChoice::Lowpass(0.3)));
        assert_eq!("2".parse(), Ok(OsmFilterChoice::Lowpass(2.0)));
        for bad in ["0", "-1", "nan", "inf"] {
            assert_eq!(
                bad.parse::<OsmFilterChoice>(),
                Err(OsmFilterChoiceError::CutOff)
            );
        }
        for bad in ["", "lowpass", "default:3"] {
            assert_eq!(
                bad.parse::<OsmFilterChoice>(),
                Err(OsmFilterChoiceError::Unknown)
            );
        }
    }
}
