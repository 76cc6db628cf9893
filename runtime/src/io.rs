//! The boundary between the pure control loop and the world. (Being written.)
