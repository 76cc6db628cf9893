//! The EtherCAT backend (ethercrab). (Being written.)
