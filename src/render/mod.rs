//! Drawing the hand: the tactile heatmap (egui painter, 2D) and the 3D
//! skeleton (three-d on egui's glow context). Both take their geometry from
//! [`crate::sim::hand::HandSkeleton`], the same hand the simulator uses.

pub mod hand3d;
pub mod heatmap;
pub mod user_hand;
