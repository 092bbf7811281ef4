//! A route from a start to a goal on a real terrain model, planned by a
//! learned model, that never enters a cell steeper than a slope limit or
//! without data.
//!
//! The map is turned into the model's inputs by its [`InputConventions`](crate::conventions::InputConventions)
//! (image 0..1, absolute elevation in metres: each model window makes it
//! relative); the cells the rover may enter are the passable ones of
//! [`Dtm::passable`]. A map no larger than the model's tile is planned by
//! svin-core (the deployed planner) and rolled out greedily over passable
//! cells; should that rollout stall, the exact planner on the same learned
//! reward finishes the job (and says so). A larger map gets the global value
//! map of the learned reward (the reward mosaic, then the exact planner) and
//! the route descends along it.

mod plan;
mod terrain;
mod tile;

pub use plan::{
    map_layers, plan_route, route_block, Planner, Route, RouteError, RouteInput, TileModel,
};
pub use terrain::{
    fill_nodata, reachable, slope_cost, snap_to_passable, Dtm, DEFAULT_MAX_SLOPE_DEG,
    SLOPE_COST_SCALE_DEG,
};
