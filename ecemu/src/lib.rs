//! # taut-ecemu
//!
//! A test-only emulated EtherCAT segment: software SubDevices that answer the frames an
//! ethercrab MainDevice sends. (Being written.)
