//! (Being written: see the modelgen issue.)
