//! Host side of Rover SVIN's firmware-sim: the closed replanning simulator ([`sim`]).
//! The binary (`src/main.rs`) dispatches to it and to the parity checker.

pub mod sim;
