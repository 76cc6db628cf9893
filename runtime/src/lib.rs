//! # taut-runtime
//!
//! Runs a generated controller: the cyclic executor, trajectories, the drive layer, the
//! supervisor and the `Io` backends (simulated plant, EtherCAT). It never depends on the
//! symbolic engine. (Skeleton: the simulation and EtherCAT issues fill it in.)
