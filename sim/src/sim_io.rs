//! The simulated plant as an [`Io`] backend of the real-time runner
//! ([`taut_runtime::runner`]): what `taut run --dry-run` and a supervised `taut sim` run
//! against.

use crate::plant::Plant;
use crate::plant::faults::{Fault, FaultInjector, SYNC_MANAGER_WATCHDOG};
use crate::scenario::Disturbance;
use taut_core::control::Measurements;
use taut_runtime::io::{Command, Exchange, Health, Io, IoError, Truth, cia402, units};

/// The simulated plant as an [`Io`]: sensors read at the cycle's start, the command held
/// over the control period in `substeps` plant steps (zero-order hold), exactly as
/// [`crate::sim::run`] does, with the scenario's disturbances applied at every substep.
///
/// The drives are emulated as CiA 402 devices ([`cia402::next`]): they follow the speed
/// command only in *operation enabled*; in any other state they hold the motor at zero
/// speed (as if a brake held the drum — the plant has no free-wheeling winch). With
/// [`SimIo::assume_enabled`] the drives follow the command whatever the controlword (what
/// `taut sim` assumes). There is no bus: the working counter is 0 of 0, no SubDevices,
/// every load-cell toggle flips each cycle.
pub struct SimIo<const M: usize> {
    plant: Plant,
    units: [units::AxisUnits; M],
    period: f64,
    substeps: usize,
    h: f64,
    cycle: u64,
    active: Vec<usize>,
    disturbances: Vec<Disturbance>,
    td: Vec<f64>,
    push: Vec<f64>,
    motor: [f64; M],
    drives: [cia402::State; M],
    previous_cw: [u16; M],
    assume_enabled: bool,
    toggle: bool,
    faults: FaultInjector,
    /// Time the loop was stalled (s), added to the cycle count's time.
    stalled: f64,
}

impl<const M: usize> SimIo<M> {
    /// The plant `plant` driven at control period `period` (s), with `disturbances`
    /// (external pushes; empty for none). The drives start in *switch on disabled*.
    ///
    /// # Panics
    ///
    /// Never; a plant with a number of cables other than `M` gets `M` clipped commands
    /// (construct it from the same robot as the controller).
    pub fn new(plant: Plant, period: f64, disturbances: Vec<Disturbance>) -> Self {
        let step = plant.options().step;
        let substeps = ((period / step) * (1.0 - 1e-12)).ceil().max(1.0) as usize;
        let h = period / substeps as f64;
        let drive = plant.robot().drive;
        let active = plant.robot().dof.active().to_vec();
        let n = active.len();
        SimIo {
            units: [units::AxisUnits::from_drive(&drive); M],
            plant,
            period,
            substeps,
            h,
            cycle: 0,
            td: vec![0.0; n],
            push: vec![0.0; n],
            active,
            disturbances,
            motor: [0.0; M],
            drives: [cia402::State::SwitchOnDisabled; M],
            previous_cw: [0; M],
            assume_enabled: false,
            toggle: false,
            faults: FaultInjector::default(),
            stalled: 0.0,
        }
    }

    /// Injects `faults` ([`crate::plant::faults`]) into the plant, its readings and its
    /// drives, at their start times on this backend's clock ([`SimIo::time`]).
    pub fn with_faults(mut self, faults: &[Fault]) -> Self {
        self.faults = FaultInjector::new(faults);
        self
    }

    /// Drives follow the speed command whatever the controlword (as `taut sim`).
    pub fn assume_enabled(mut self) -> Self {
        self.assume_enabled = true;
        self.drives = [cia402::State::OperationEnabled; M];
        self
    }

    /// The plant.
    pub fn plant(&self) -> &Plant {
        &self.plant
    }

    /// The plant, to inject faults in tests (e.g. change its state between cycles).
    pub fn plant_mut(&mut self) -> &mut Plant {
        &mut self.plant
    }

    /// Simulation time of the next read (s).
    pub fn time(&self) -> f64 {
        self.cycle as f64 * self.period + self.stalled
    }

    /// Integrates the plant over `h` with the current motor commands and disturbances,
    /// from time `t`, in steps of at most the substep.
    fn integrate(&mut self, t: f64, duration: f64) {
        let steps = ((duration / self.h) * (1.0 - 1e-12)).ceil().max(1.0) as usize;
        let h = duration / steps as f64;
        for s in 0..steps {
            let ts = t + s as f64 * h;
            let push = self.disturbance_at(ts);
            for (d, &c) in self.td.iter_mut().zip(&self.active) {
                *d = -push[c]; // eq. (5): T_d on the left-hand side
            }
            self.plant.step_by(h, &self.motor, &self.td);
        }
    }

    /// Plant steps per control period.
    pub fn substeps(&self) -> usize {
        self.substeps
    }

    /// The emulated drive states.
    pub fn drive_states(&self) -> &[cia402::State; M] {
        &self.drives
    }

    /// The disturbances' force at `t` on the body where the plant has it now (a hand's
    /// depends on the pose).
    fn disturbance_at(&self, t: f64) -> [f64; 6] {
        let mut f = [0.0; 6];
        if self.disturbances.is_empty() {
            return f;
        }
        let pose = self.plant.pose();
        for d in &self.disturbances {
            for (a, b) in f.iter_mut().zip(d.at(t, &pose)) {
                *a += b;
            }
        }
        f
    }
}

impl<const M: usize> Io<M> for SimIo<M> {
    fn read(
        &mut self,
        measured: &mut Measurements<M>,
        health: &mut Health<M>,
    ) -> Result<(), IoError> {
        let t = self.time();
        self.plant.read_sensors(
            &mut measured.lengths,
            &mut measured.cable_rates,
            &mut measured.forces,
        );
        self.faults
            .sensors(t, self.period, &mut measured.lengths, &mut measured.forces);
        let push = self.disturbance_at(t);
        for (p, &c) in self.push.iter_mut().zip(&self.active) {
            *p = push[c];
        }
        self.toggle = !self.toggle;
        health.cycle = self.cycle;
        health.time = t;
        health.exchange = Exchange::Ok;
        health.wkc_expected = 0;
        health.wkc = 0;
        health.devices = 0;
        health.dc_time = None;
        for i in 0..M {
            health.statusword[i] = cia402::statusword(self.drives[i]);
            health.drive_fresh[i] = true;
            health.load_cell_status[i] = if self.toggle { 0x8000 } else { 0 };
            health.load_cell_toggle[i] = self.toggle;
        }
        Ok(())
    }

    fn write(&mut self, command: &Command<M>) -> Result<(), IoError> {
        let t = self.time();
        for i in 0..M {
            if !self.assume_enabled {
                self.drives[i] =
                    cia402::next(self.drives[i], command.controlword[i], self.previous_cw[i]);
                self.previous_cw[i] = command.controlword[i];
            }
            self.motor[i] = if self.drives[i] == cia402::State::OperationEnabled {
                self.units[i].motor_rad_s(command.cable_speed[i])
            } else {
                0.0
            };
        }
        self.faults.plant(t, self.period, &mut self.plant);
        self.faults.drives(t, self.period, &mut self.motor);
        for s in 0..self.substeps {
            let ts = t + s as f64 * self.h;
            let push = self.disturbance_at(ts);
            for (d, &c) in self.td.iter_mut().zip(&self.active) {
                *d = -push[c]; // eq. (5): T_d on the left-hand side
            }
            self.plant.step_by(self.h, &self.motor, &self.td);
        }
        self.cycle += 1;
        if !self.plant.is_finite() {
            return Err(IoError::Diverged { time: self.time() });
        }
        Ok(())
    }

    fn truth(&self) -> Option<Truth<'_>> {
        Some(Truth {
            q: self.plant.q(),
            tensions: self.plant.tensions(),
            push: &self.push,
        })
    }

    /// A `cycle_stall` due at this cycle: the plant runs on for the stall with the last
    /// commands (the drives keep them; after [`SYNC_MANAGER_WATCHDOG`] without new outputs
    /// they stop and go to Fault), and the next read is that much later.
    fn stall_ns(&mut self) -> u64 {
        let t = self.time();
        let Some(stall) = self.faults.take_stall(t, self.period) else {
            return 0;
        };
        // Whole control periods, at least one.
        let stall = (stall / self.period).round().max(1.0) * self.period;
        let running = stall.min(SYNC_MANAGER_WATCHDOG);
        self.integrate(t, running);
        if stall > running {
            for i in 0..M {
                self.motor[i] = 0.0;
                if self.drives[i] == cia402::State::OperationEnabled {
                    self.drives[i] = cia402::State::Fault;
                }
            }
            self.integrate(t + running, stall - running);
        }
        self.stalled += stall;
        (stall * 1e9).round() as u64
    }
}
