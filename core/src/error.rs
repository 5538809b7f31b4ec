//! The core's one error type.

/// Why the core refused an input. Every public entry point of the core returns this instead of
/// panicking; the `&'static str` names the offending setting with the names used in
/// `MODEL.md` and in the scenario and design files (`"R"`, `"zeta"`, `"wind.u_star"`, ...).
///
/// New variants may be added (`#[non_exhaustive]`): match with a wildcard arm.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[non_exhaustive]
pub enum Error {
    /// A value is NaN or infinite.
    NonFinite(&'static str),
    /// A value that must be strictly positive is zero or negative.
    NotPositive(&'static str),
    /// A value that must not be negative is negative.
    Negative(&'static str),
    /// A value is outside the range the setting accepts (a probability above 1, a count of
    /// zero, a horizon beyond what the core can represent, ...).
    OutOfRange(&'static str),
    /// A lower bound is above its upper bound.
    InvertedBounds(&'static str),
    /// The target field has no targets: `T_h / T_tot` is undefined.
    EmptyField,
    /// More items than a fixed-capacity buffer holds (and the work cannot be batched).
    Capacity {
        /// What overflowed (`"targets"`, `"grid cells"`, `"parcels"`, ...).
        what: &'static str,
        /// How many were asked for (saturated at `u32::MAX`).
        needed: u32,
        /// How many fit.
        capacity: u32,
    },
    /// The input needs a part of the core that this build was compiled without: `"droplets"`
    /// (a radius spectrum other than `mono`, or droplets small enough to take the exponential
    /// step; the `droplets` feature, on by default).
    Unsupported(&'static str),
}

impl core::fmt::Display for Error {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Error::NonFinite(n) => write!(f, "{n} is not a finite number"),
            Error::NotPositive(n) => write!(f, "{n} must be greater than zero"),
            Error::Negative(n) => write!(f, "{n} must not be negative"),
            Error::OutOfRange(n) => write!(f, "{n} is out of range"),
            Error::InvertedBounds(n) => write!(f, "{n}: lower bound above upper bound"),
            Error::EmptyField => write!(f, "the target field has no targets"),
            Error::Capacity {
                what,
                needed,
                capacity,
            } => {
                write!(f, "{needed} {what} exceed the capacity of {capacity}")
            }
            Error::Unsupported(n) => {
                write!(
                    f,
                    "this scenario or design needs the core's `{n}` feature, which this build lacks"
                )
            }
        }
    }
}

impl core::error::Error for Error {}

/// Checks that `x` is finite.
pub(crate) fn finite<R: crate::Real>(x: R, name: &'static str) -> Result<R, Error> {
    if x.is_finite() {
        Ok(x)
    } else {
        Err(Error::NonFinite(name))
    }
}

/// Checks that `x` is finite and `> 0`.
pub(crate) fn positive<R: crate::Real>(x: R, name: &'static str) -> Result<R, Error> {
    finite(x, name)?;
    if x > R::ZERO {
        Ok(x)
    } else {
        Err(Error::NotPositive(name))
    }
}

/// Checks that `x` is finite and `>= 0`.
pub(crate) fn non_negative<R: crate::Real>(x: R, name: &'static str) -> Result<R, Error> {
    finite(x, name)?;
    if x >= R::ZERO {
        Ok(x)
    } else {
        Err(Error::Negative(name))
    }
}
