//! (Being written: see the foundation issue.)
