pub mod frames;
pub mod scene;
