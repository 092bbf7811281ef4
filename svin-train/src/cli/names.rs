//! Option values read by name: clap lists the valid names in `--help` and in the error
//! for any other, and the value is the library type's own `FromStr` (the library crates
//! carry no clap derives).

use clap::builder::{PossibleValuesParser, TypedValueParser};
use std::fmt::Display;
use std::str::FromStr;

/// A value parser of `T` that accepts exactly `names` (listed in `--help`), each read by
/// `T`'s `FromStr`.
pub fn parser<T>(names: &'static [&'static str]) -> impl TypedValueParser<Value = T>
where
    T: FromStr + Clone + Send + Sync + 'static,
    T::Err: Display,
{
    PossibleValuesParser::new(names.iter().copied())
        .try_map(|s: String| s.parse::<T>().map_err(|e| e.to_string()))
}

/// The error of a name that is none of `valid`: `unknown WHAT "GOT"; valid: a, b, c`.
pub fn unknown(what: &str, got: &str, valid: &[&str]) -> String {
    format!("unknown {what} {got:?}; valid: {}", valid.join(", "))
}
