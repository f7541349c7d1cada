//! Speeds and frequencies with units: rpm, Hz, rad/s.

use std::f64::consts::PI;
use std::fmt;

/// A unit for speeds and frequencies.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SpeedUnit {
    /// Revolutions per minute.
    Rpm,
    /// Hertz (revolutions or cycles per second).
    Hz,
    /// Radians per second (SI, the solver's unit).
    #[default]
    RadPerS,
}

impl SpeedUnit {
    /// rad/s per one of this unit.
    pub fn factor(self) -> f64 {
        match self {
            SpeedUnit::Rpm => 2.0 * PI / 60.0,
            SpeedUnit::Hz => 2.0 * PI,
            SpeedUnit::RadPerS => 1.0,
        }
    }

    /// Converts a value in rad/s into this unit.
    pub fn from_rad_s(self, v: f64) -> f64 {
        v / self.factor()
    }

    /// Converts a value in this unit into rad/s.
    pub fn to_rad_s(self, v: f64) -> f64 {
        v * self.factor()
    }

    /// Parses a unit name: `rpm`, `Hz`, `rad/s` (case-insensitive, `rad/sec` and `rads` too).
    pub fn parse(s: &str) -> Option<Self> {
        match s.trim().to_ascii_lowercase().as_str() {
            "rpm" | "r/min" => Some(Self::Rpm),
            "hz" | "1/s" => Some(Self::Hz),
            "rad/s" | "rad/sec" | "rads" | "rad·s⁻¹" => Some(Self::RadPerS),
            _ => None,
        }
    }
}

impl fmt::Display for SpeedUnit {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            SpeedUnit::Rpm => "rpm",
            SpeedUnit::Hz => "Hz",
            SpeedUnit::RadPerS => "rad/s",
        })
    }
}

/// Why a speed could not be read.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SpeedError {
    /// No unit after the number.
    #[error("speed '{0}' needs a unit: rpm, Hz or rad/s (e.g. 4000rpm)")]
    MissingUnit(String),
    /// Unknown unit.
    #[error("speed '{0}': unknown unit '{1}' (use rpm, Hz or rad/s)")]
    UnknownUnit(String, String),
    /// Not a number, or not finite.
    #[error("speed '{0}' is not a finite number with a unit")]
    NotANumber(String),
}

/// Parses `4000rpm`, `66.7 Hz`, `418.9rad/s` into rad/s.
pub fn parse_speed(s: &str) -> Result<f64, SpeedError> {
    let t = s.trim();
    let split = t
        .char_indices()
        .find(|&(i, c)| {
            !(c.is_ascii_digit()
                || c == '.'
                || c == '+'
                || c == '-'
                || ((c == 'e' || c == 'E')
                    && i > 0
                    && t[i + 1..]
                        .starts_with(|d: char| d.is_ascii_digit() || d == '-' || d == '+')))
        })
        .map_or(t.len(), |(i, _)| i);
    let (num, unit) = t.split_at(split);
    let v: f64 = num
        .trim()
        .parse()
        .map_err(|_| SpeedError::NotANumber(s.to_owned()))?;
    if !v.is_finite() {
        return Err(SpeedError::NotANumber(s.to_owned()));
    }
    if unit.trim().is_empty() {
        return Err(SpeedError::MissingUnit(s.to_owned()));
    }
    let u = SpeedUnit::parse(unit)
        .ok_or_else(|| SpeedError::UnknownUnit(s.to_owned(), unit.trim().to_owned()))?;
    Ok(u.to_rad_s(v))
}

/// `count` speeds evenly from `start` to `stop` (both included; at least two).
pub fn even_speeds(start: f64, stop: f64, count: usize) -> Vec<f64> {
    let n = count.max(2);
    (0..n)
        .map(|i| start + (stop - start) * i as f64 / (n - 1) as f64)
        .collect()
}

/// Parses a speed range `start:stop:count`, e.g. `0:10000rpm:101` (the unit of `stop` applies
/// to a bare `start`), into `count` (2 to `most`) equally spaced speeds in rad/s.
pub fn parse_speed_range(s: &str, most: usize) -> Result<Vec<f64>, String> {
    let parts: Vec<&str> = s.split(':').collect();
    if parts.len() != 3 {
        return Err(format!(
            "speed range '{s}' must be start:stop:count, e.g. 0:10000rpm:101"
        ));
    }
    let stop = parse_speed(parts[1]).map_err(|e| e.to_string())?;
    let unit = parts[1]
        .trim()
        .trim_start_matches(|c: char| c.is_ascii_digit() || ".+-eE".contains(c));
    let start = match parse_speed(parts[0]) {
        Ok(v) => v,
        Err(SpeedError::MissingUnit(_)) => {
            parse_speed(&format!("{}{unit}", parts[0].trim())).map_err(|e| e.to_string())?
        }
        Err(e) => return Err(e.to_string()),
    };
    let count: usize = parts[2].trim().parse().map_err(|_| {
        format!(
            "speed range '{s}': count '{}' is not a whole number",
            parts[2]
        )
    })?;
    if count < 2 {
        return Err(format!("speed range '{s}': count must be at least 2"));
    }
    if count > most {
        return Err(format!("speed range '{s}': at most {most} speeds"));
    }
    if stop <= start {
        return Err(format!("speed range '{s}': stop must be above start"));
    }
    Ok(even_speeds(start, stop, count))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_units() {
        assert!((parse_speed("4000rpm").unwrap() - 4000.0 * PI / 30.0).abs() < 1e-12);
        assert!((parse_speed("50 Hz").unwrap() - 100.0 * PI).abs() < 1e-12);
        assert_eq!(parse_speed("1e3rad/s").unwrap(), 1000.0);
        assert_eq!(parse_speed("-2.5e-1rad/s").unwrap(), -0.25);
        assert!(matches!(
            parse_speed("4000"),
            Err(SpeedError::MissingUnit(_))
        ));
        assert!(matches!(
            parse_speed("4000rps"),
            Err(SpeedError::UnknownUnit(..))
        ));
        assert!(matches!(
            parse_speed("fastrpm"),
            Err(SpeedError::NotANumber(_))
        ));
        assert!(matches!(
            parse_speed("infrpm"),
            Err(SpeedError::NotANumber(_))
        ));
    }
}
