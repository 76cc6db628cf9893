//! The runner over the **real EtherCAT code path** without hardware: ethercrab, taut's
//! bring-up and `EthercatIo` (PDO encode/decode, working counters, DC) against the
//! emulated paper segment of `taut-ecemu` (4 × EPOS4, EK1100, 4 × EL3356) served
//! in-process, the simulated plant behind the emulated drives and load cells.
//!
//! ```sh
//! cargo run --release -p taut-sim --example emulated [--wall] [scenarios/<name>.toml] [duration_s]
//! ```
//!
//! `--wall`: the hardware path unchanged (`runner::run_ethercat`: the DC-paced wall clock,
//! in real time) with only the transport swapped for the emulated segment; a smoke test of
//! that path, whose timing depends on this machine.
//!
//! Time is the segment's simulated clock (each frame moves it by 5 µs, each cycle starts
//! 1 ms after the previous one): the runner uses a [`CycleClock`] over it, so the run
//! goes as fast as the machine allows. The plant's state is copied out of the segment for
//! the log's truth columns, and the run is compared with `taut sim` on the same scenario
//! (the EtherCAT path adds one cycle of output delay: outputs written in cycle k travel
//! with the frame of cycle k + 1).

use ethercrab::{MainDevice, MainDeviceConfig, RetryBehaviour};
use futures_lite::future::block_on;
use std::f64::consts::TAU;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::{Arc, Mutex};
use std::time::Duration;
use taut_core::control::{CableController, Measurements};
use taut_ecemu::{
    CycleIo, Segment, SimClock, Timing, Transport, install_thread_clock, spawn_in_process,
    thread_clock_now,
};
use taut_generated::paper_config1 as robot;
use taut_runtime::ethercat::{
    BringUpOptions, EthercatIo, Hardware, bring_up, generous_timeouts, leak_storage,
};
use taut_runtime::io::{Command, Health, Io, IoError, Truth};
use taut_runtime::runner::{
    self, CycleClock, CycleStart, RunOptions, RunResult, Runner, write_csv,
};
use taut_sim::Scenario;
use taut_sim::plant::Plant;

const M: usize = 4;

/// The simulated plant behind the emulated devices: drive i winds cable i, load cell i
/// measures it (the hardware file's bus order). Also the rig of the runtime's emulated
/// tests (`tests/ethercat_emulated.rs`, `tests/runner_emulated.rs` include this file).
pub struct PlantApp {
    plant: Plant,
    pending_s: f64,
    counts_per_radian: f64,
    newtons_per_digit: f64,
    zero: Vec<f64>,
    truth: Arc<Mutex<Snapshot>>,
}

/// The plant's state after the cycle the inputs were latched in (the log's truth).
#[derive(Clone, Debug, Default)]
pub struct Snapshot {
    q: Vec<f64>,
    tensions: Vec<f64>,
}

impl PlantApp {
    /// `plant` behind the segment: encoder counts per motor radian from `robot`'s drive,
    /// the load cells' newtons per digit from `hardware`; with the shared snapshot of the
    /// plant's truth it updates every cycle.
    pub fn new(
        plant: Plant,
        robot: &taut_model::Robot,
        hardware: &Hardware,
    ) -> (Self, Arc<Mutex<Snapshot>>) {
        let truth = Arc::new(Mutex::new(Snapshot {
            q: plant.q().to_vec(),
            tensions: plant.tensions().to_vec(),
        }));
        let app = PlantApp {
            zero: vec![0.0; plant.q().len()],
            plant,
            pending_s: 0.0,
            counts_per_radian: f64::from(robot.drive.encoder_counts) / TAU,
            newtons_per_digit: hardware.calibration(0).map_or(0.001, |c| c.scale),
            truth: truth.clone(),
        };
        (app, truth)
    }
}

impl taut_ecemu::Application for PlantApp {
    fn cycle(&mut self, io: &mut CycleIo<'_>) {
        let mut speed = [0.0; M];
        for (s, d) in speed.iter_mut().zip(io.drives.iter()) {
            let per_unit = taut_ecemu::devices::rpm_per_unit(d.velocity_unit).unwrap_or(1.0);
            if d.enabled {
                *s = f64::from(d.target_velocity) * per_unit * TAU / 60.0;
            }
        }
        let h = self.plant.options().step;
        self.pending_s += io.dt_ns as f64 * 1e-9;
        while self.pending_s >= h {
            self.plant.step(&speed, &self.zero);
            self.pending_s -= h;
        }
        for (i, d) in io.drives.iter_mut().enumerate() {
            let per_unit = taut_ecemu::devices::rpm_per_unit(d.velocity_unit).unwrap_or(1.0);
            d.position_actual =
                (self.plant.motor_angles()[i] * self.counts_per_radian).floor() as i64 as i32;
            d.velocity_actual =
                (self.plant.motor_speeds()[i] * 60.0 / TAU / per_unit).round() as i32;
        }
        for (i, c) in io.load_cells.iter_mut().enumerate() {
            c.value = (self.plant.tensions()[i] / self.newtons_per_digit).round() as i32;
        }
        if let Ok(mut t) = self.truth.lock() {
            t.q.copy_from_slice(self.plant.q());
            t.tensions.copy_from_slice(self.plant.tensions());
        }
    }
}

/// [`EthercatIo`] with the plant's truth for the log (copied at each read, no allocation).
struct WithTruth<'a> {
    io: EthercatIo<'a, M>,
    shared: Arc<Mutex<Snapshot>>,
    copy: Snapshot,
    push: Vec<f64>,
}

impl Io<M> for WithTruth<'_> {
    fn read(
        &mut self,
        measured: &mut Measurements<M>,
        health: &mut Health<M>,
    ) -> Result<(), IoError> {
        self.io.read(measured, health)?;
        if let Ok(t) = self.shared.lock() {
            self.copy.q.copy_from_slice(&t.q);
            self.copy.tensions.copy_from_slice(&t.tensions);
        }
        Ok(())
    }

    fn write(&mut self, command: &Command<M>) -> Result<(), IoError> {
        self.io.write(command)
    }

    fn truth(&self) -> Option<Truth<'_>> {
        Some(Truth {
            q: &self.copy.q,
            tensions: &self.copy.tensions,
            push: &self.push,
        })
    }
}

/// The runner's clock over the segment's simulated clock: cycle k starts at
/// `origin + k · period` (or later, if the frames of the cycle before took longer).
struct EmulatedClock {
    clock: SimClock,
    origin: u64,
    period_ns: u64,
}

impl CycleClock for EmulatedClock {
    fn start_cycle(&mut self, k: u64) -> CycleStart {
        let deadline = self.origin + k * self.period_ns;
        let start = deadline.max(self.clock.now_ns());
        self.clock.advance_to(start);
        CycleStart {
            time_ns: start - self.origin,
            late_ns: start - deadline,
        }
    }

    fn now_ns(&mut self) -> u64 {
        self.clock.now_ns() - self.origin
    }

    fn period_ns(&self) -> u64 {
        self.period_ns
    }

    fn is_simulated(&self) -> bool {
        true
    }
}

/// One exchange, then the encoder zero: the body stands at `home_lengths`.
fn rezero(io: &mut EthercatIo<'_, M>, home_lengths: [f64; M]) -> Result<(), String> {
    let mut measured = Measurements {
        lengths: [0.0; M],
        cable_rates: [0.0; M],
        forces: [0.0; M],
    };
    let mut health = Health::<M>::default();
    io.read(&mut measured, &mut health)
        .map_err(|e| e.to_string())?;
    io.rezero(home_lengths);
    Ok(())
}

fn main() -> ExitCode {
    // The compiled controllers, as the `taut` binary installs them.
    taut_runtime::controllers::set_compiled(taut_runtime::controllers::Compiled {
        source_hash: taut_generated::source_hash,
        controller: taut_generated::controller,
    });
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

fn run() -> Result<(), String> {
    let wall = std::env::args().any(|a| a == "--wall");
    let mut args = std::env::args().skip(1).filter(|a| a != "--wall");
    let path = args.next().map_or_else(
        || PathBuf::from("scenarios/config1-circle-s1.toml"),
        PathBuf::from,
    );
    let duration = args
        .next()
        .and_then(|d| d.parse::<f64>().ok())
        .or(Some(5.0));
    let scenario = Scenario::load(&path).map_err(|e| e.to_string())?;
    let hw_path = PathBuf::from(format!("robots/hardware/{}.hardware.toml", robot::NAME));
    let result = closed_loop(&scenario, &hw_path, duration, wall)?;
    let mode = if wall {
        "wall clock, DC-paced"
    } else {
        "simulated clock"
    };
    println!(
        "{} ({mode}): {} cycles, drives enabled at t = {:?} s, ended: {:?}",
        result.sim.scenario,
        result.sim.log.len(),
        result.trajectory_start,
        result.ending
    );
    if wall {
        for e in &result.sim.metrics.errors {
            println!(
                "  {:>5}: estimated max {:.3} {}, RMSE {:.3} {}",
                e.coordinate, e.max_abs, e.unit, e.rmse, e.unit
            );
        }
        let s = &result.stats;
        println!(
            "  cycle: mean {:.1} µs, max {:.1} µs, {} overruns, max jitter {:.1} µs (this machine)",
            s.mean_duration_ns() * 1e-3,
            s.max_duration_ns as f64 * 1e-3,
            s.overruns,
            s.max_jitter_ns as f64 * 1e-3
        );
    } else {
        // The same scenario in `taut sim`'s loop (no bus, no supervisor), for comparison.
        let mut short = scenario.clone();
        short.duration = duration.unwrap_or(scenario.duration);
        let sim = taut_sim::run(&short).map_err(|e| e.to_string())?;
        println!("  true error over EtherCAT (emulated) | taut sim:");
        for e in &result.sim.metrics.errors {
            let s = sim.metrics.error(&e.coordinate);
            println!(
                "  {:>5}: max {:.3} {}, RMSE {:.3} | max {:.3}, RMSE {:.3}",
                e.coordinate,
                e.max_abs,
                e.unit,
                e.rmse,
                s.map_or(f64::NAN, |s| s.max_abs),
                s.map_or(f64::NAN, |s| s.rmse)
            );
        }
        println!(
            "  true tension {:.2}–{:.2} N | {:.2}–{:.2} N",
            result.sim.metrics.force_min,
            result.sim.metrics.force_max,
            sim.metrics.force_min,
            sim.metrics.force_max
        );
    }
    for f in &result.faults {
        println!("  fault at {:.4} s: {:?}", f.time_ns as f64 * 1e-9, f.cause);
    }
    let out = PathBuf::from("out");
    std::fs::create_dir_all(&out).map_err(|e| e.to_string())?;
    let csv = out.join(format!("{}-emulated.csv", result.sim.scenario));
    write_csv(&result, &csv).map_err(|e| e.to_string())?;
    println!("  log: {}", csv.display());
    Ok(())
}

/// ethercrab over the in-process transport to `segment`, with `clock` (the segment's)
/// installed as this thread's clock for ethercrab's `now`; ethercrab's own timeouts are
/// wall-clock and generous.
pub fn connect(
    segment: Segment,
    clock: &SimClock,
) -> Result<(Transport, MainDevice<'static>), String> {
    let (tx, rx, pdu_loop) = leak_storage()
        .try_split()
        .map_err(|()| "frame storage already split".to_string())?;
    let transport = spawn_in_process(Arc::new(Mutex::new(segment)), tx, rx);
    let md = MainDevice::new(
        pdu_loop,
        generous_timeouts(),
        MainDeviceConfig {
            dc_static_sync_iterations: 500,
            retry_behaviour: RetryBehaviour::None,
        },
    );
    install_thread_clock(clock);
    Ok((transport, md))
}

/// Bring-up on the simulated clock: not paced, short DC alignment.
pub fn bring_up_options(period_ns: u64) -> BringUpOptions {
    BringUpOptions {
        period: Duration::from_nanos(period_ns),
        now: thread_clock_now,
        pace: false,
        dc_align_cycles: 100,
        op_cycles: 2_000,
        sync0_start_delay: Duration::from_millis(10),
    }
}

/// The closed loop over the emulated segment: `scenario` (paper-config1, the generated
/// defaults) for `duration` s of trajectory, the hardware file at `hw_path`. `wall`: the
/// hardware path unchanged (`runner::run_ethercat`, DC-paced wall clock, real time, no
/// truth); otherwise the runner on the segment's simulated clock, with the plant's truth
/// in the log.
pub fn closed_loop(
    scenario: &Scenario,
    hw_path: &Path,
    duration: Option<f64>,
    wall: bool,
) -> Result<RunResult, String> {
    if scenario.robot.name != robot::NAME || !scenario.controller_overrides().is_empty() {
        return Err(format!(
            "this example runs {} with the generated defaults; {} is for {} or overrides them",
            robot::NAME,
            scenario.file.display(),
            scenario.robot.name
        ));
    }
    let hardware = Hardware::load(hw_path, &scenario.robot).map_err(|e| e.to_string())?;
    // The plant behind the segment, at home.
    let home = scenario.robot.home_coordinates();
    let plant = Plant::new(&scenario.robot, &home, scenario.limits, &scenario.plant)
        .map_err(|e| e.to_string())?;
    let home_lengths: [f64; M] = std::array::from_fn(|i| plant.cable_lengths()[i]);
    let n = plant.q().len();
    let (app, shared) = PlantApp::new(plant, &scenario.robot, &hardware);
    let snapshot = shared.lock().map_err(|e| e.to_string())?.clone();
    let clock = SimClock::new(1_000_000_000);
    let mut segment = Segment::paper(clock.clone());
    segment.set_timing(Timing {
        frame_ns: 5_000,
        // --wall: every process-data frame is one period of simulated time.
        cycle_ns: if wall { 1_000_000 } else { 0 },
    });
    segment.set_application(Box::new(app));

    let (transport, md) = connect(segment, &clock)?;
    let controller = robot::Controller::default();
    let options = RunOptions {
        duration,
        ..RunOptions::default()
    };
    let period_ns = (controller.period() * 1e9).round() as u64;
    let bring_up_options = bring_up_options(period_ns);
    if wall {
        let overrides = scenario.controller_overrides();
        let result = taut_sim::dry_run::check_trajectory(scenario)
            .map_err(|e| e.to_string())
            .and_then(|()| {
                runner::run_ethercat(
                    &md,
                    &hardware,
                    scenario.plan(),
                    &overrides,
                    &options,
                    &bring_up_options,
                )
                .map_err(|e| e.to_string())
            });
        transport.stop();
        return result;
    }
    let runner = Runner::new(scenario.plan(), controller, &options).map_err(|e| e.to_string())?;
    let mut io = block_on(bring_up::<M>(
        &md,
        &hardware,
        &scenario.robot,
        home_lengths,
        &bring_up_options,
    ))
    .map_err(|e| e.to_string())?;
    // Zero the encoders on a full exchange in OP (the bring-up zeroes them on its last
    // cycle's inputs, which the emulated drives fill only from their first OP cycle on).
    rezero(&mut io, home_lengths)?;
    let mut cycle_clock = EmulatedClock {
        origin: clock.now_ns(),
        clock: clock.clone(),
        period_ns,
    };
    let mut io = WithTruth {
        io,
        shared,
        copy: snapshot,
        push: vec![0.0; n],
    };
    let result = runner.run(&mut io, &mut cycle_clock);
    let _ = block_on(io.io.shutdown());
    transport.stop();
    Ok(result)
}
