//! The safety supervisor. (Being written.)
