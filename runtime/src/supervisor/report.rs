//! What the runner tells the supervisor each cycle ([`CycleReport`]) and its parts.

/// Expected and actual working counter of one process-data exchange (one frame / PDI
/// group). ethercrab does not check working counters; the runner copies both here.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub struct Wkc {
    /// The working counter the exchange should return (3 per device with inputs and
    /// outputs for an LRW, as computed by the runner from the mapping).
    pub expected: u16,
    /// The working counter that came back; 0 when the frame was lost (timed out).
    pub actual: u16,
}

impl Wkc {
    /// A matching working counter of `n`.
    pub const fn ok(n: u16) -> Self {
        Wkc {
            expected: n,
            actual: n,
        }
    }

    /// Whether actual equals expected.
    pub const fn is_ok(self) -> bool {
        self.expected == self.actual
    }

    /// Whether nothing came back (actual 0 while something was expected).
    pub const fn is_lost(self) -> bool {
        self.actual == 0 && self.expected != 0
    }
}

/// EtherCAT application-layer state of a device (register 0x0130, AL status).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum AlState {
    /// INIT (1).
    Init,
    /// PRE-OP (2).
    PreOp,
    /// BOOT (3).
    Bootstrap,
    /// SAFE-OP (4): inputs valid, outputs ignored by the device.
    SafeOp,
    /// OP (8): the only state the supervisor accepts while running.
    Op,
    /// The error indicator (bit 4) is set; carries the state nibble.
    Error(u8),
    /// Any other value of the state nibble (or a read that failed).
    Unknown(u8),
}

impl AlState {
    /// Decodes the AL status register's low byte: state in bits 0–3, error indicator in
    /// bit 4.
    pub const fn from_register(raw: u8) -> Self {
        if raw & 0x10 != 0 {
            return AlState::Error(raw & 0x0F);
        }
        match raw & 0x0F {
            1 => AlState::Init,
            2 => AlState::PreOp,
            3 => AlState::Bootstrap,
            4 => AlState::SafeOp,
            8 => AlState::Op,
            other => AlState::Unknown(other),
        }
    }

    /// Whether the device is in OP without the error indicator.
    pub const fn is_op(self) -> bool {
        matches!(self, AlState::Op)
    }
}

/// EL3356 status bits (object 0x6000, "RMB Inputs": sub-index n is bit n − 1).
pub mod load_cell_bits {
    /// Bit 0 (0x6000:01): underrange.
    pub const UNDERRANGE: u16 = 1 << 0;
    /// Bit 1 (0x6000:02): overrange.
    pub const OVERRANGE: u16 = 1 << 1;
    /// Bit 3 (0x6000:04): data invalid (e.g. during calibration).
    pub const DATA_INVALID: u16 = 1 << 3;
    /// Bit 6 (0x6000:07): error.
    pub const ERROR: u16 = 1 << 6;
    /// Bit 7 (0x6000:08): calibration in progress (the value is the last valid one).
    pub const CALIBRATION: u16 = 1 << 7;
    /// Bit 8 (0x6000:09): steady state (informational).
    pub const STEADY_STATE: u16 = 1 << 8;
    /// Bit 13 (0x6000:0E): sync error (distributed clocks).
    pub const SYNC_ERROR: u16 = 1 << 13;
    /// Bit 14 (0x6000:0F): TxPDO state (1 = data invalid).
    pub const TXPDO_STATE: u16 = 1 << 14;
    /// Bit 15 (0x6000:10): TxPDO toggle, flips with every fresh sample.
    pub const TXPDO_TOGGLE: u16 = 1 << 15;
    /// The default error mask: every bit above except steady state and the toggle.
    pub const DEFAULT_ERROR_MASK: u16 =
        UNDERRANGE | OVERRANGE | DATA_INVALID | ERROR | CALIBRATION | SYNC_ERROR | TXPDO_STATE;
}

/// One load cell's input this cycle.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct LoadCell {
    /// The terminal's status word ([`load_cell_bits`]).
    pub status: u16,
    /// The force, already scaled to newtons by the runner.
    pub force: f64,
}

impl LoadCell {
    /// The TxPDO toggle bit (bit 15).
    pub const fn toggle(&self) -> bool {
        self.status & load_cell_bits::TXPDO_TOGGLE != 0
    }
}

/// Everything the runner knows about one cycle. Built on the stack each cycle; the
/// supervisor only reads it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CycleReport<'a, const M: usize> {
    /// Time of the cycle (ns; simulated or bus time, monotonic). The exchange's inputs
    /// are taken to be from this time.
    pub time_ns: u64,
    /// How long the cycle's work took (ns), as the runner measured it (from the start of
    /// the cycle to the end of the exchange and the controller step).
    pub cycle_duration_ns: u64,
    /// Whether the runner missed the cycle's deadline (e.g. the frame was sent late).
    /// A duration above the period counts as an overrun too.
    pub overran: bool,
    /// Working counters of each process-data exchange of the cycle.
    pub exchanges: &'a [Wkc],
    /// AL state of every device on the bus (drives, terminals, couplers), in bus order.
    pub al_states: &'a [AlState],
    /// Statusword (0x6041) of each drive, cable order.
    pub statuswords: [u16; M],
    /// Load cell of each cable.
    pub load_cells: [LoadCell; M],
    /// The controller's cable speed commands (m/s, positive pays out).
    pub commanded_speed: [f64; M],
    /// Measured cable speeds from the drives (m/s, positive pays out).
    pub measured_speed: [f64; M],
    /// What the runner derived from the model and the controller's estimate, for the
    /// plausibility checks ([`super::plausibility`]); `None`: only the model-free ones
    /// run.
    pub model: Option<&'a super::ModelReport<M>>,
}
