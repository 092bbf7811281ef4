//! svin-lab: the research tools of Rover SVIN, beside the product: the ceilings of a
//! terrain dataset (the planner on the true, a regressed and a formula cost, and mixes
//! with a trained model), on-policy demonstrations (DAgger, [`augment`]), the cost
//! regression ([`regress`]), how a reward net uses its ReLUs ([`activity`]), the
//! ceiling on real drives (the bearing tie-break, [`bearing`]; DTM costs fitted on the
//! drives, [`slope_fit`]; learned planners' Q read out under several rules,
//! [`cached_plans`]), and the figures of failed rollouts and of the accuracy-rollout
//! frontier.

pub mod activity;
pub mod augment;
pub mod bearing;
pub mod cached_plans;
pub mod cli;
pub mod figures;
pub mod regress;
pub mod slope_fit;
