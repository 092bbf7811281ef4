//! The ground-side global value map: the learned reward of a whole
//! orbital world ([`reward_mosaic`]), its converged value toward a far goal
//! ([`global_value`]), the `.svgl` file that carries it ([`GlobalMap`]) and the
//! ring of values the onboard planner reads at the border of each tile
//! ([`border_ring`]).

mod file;
mod mosaic;
mod ring;
mod value;

pub use file::{GlobalMap, GlobalMapError, GLOBAL_FORMAT_VERSION, GLOBAL_MAGIC};
pub use mosaic::{block_count, reward_mosaic, window_around, WorldLayers, DEFAULT_BLOCK};
pub use ring::border_ring;
pub use ring::ring_cells;
pub use value::{cost_floor, global_value, step_costs, FLOOR_FRACTION};
