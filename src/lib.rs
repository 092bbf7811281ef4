//! Root package of the Rover SVIN workspace. It has no code of its own: its
//! `tests/` directory holds the cross-crate parity and bad-input tests.
