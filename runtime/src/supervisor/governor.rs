//! The tension governor: every cable speed the supervisor sends (the controller's while
//! Running, the hold's after a fault) is limited so that the drive can still stop in time.
//!
//! A cable reeled in at speed v, with the body held by the others, stretches by
//! `v · t_react + v² / (2 a)` before its drive stands still (`t_react` from the reading to
//! the drive decelerating, `a` the drive's deceleration limit), which raises its tension by
//! `EA/l` times that. Reel-in is therefore limited to the speed whose stopping stretch
//! fits the room left below `u_limit` (u_max + half the documented 10 N margin):
//!
//! ```text
//! room = max(0, u_limit − u) · l / EA                       (m of stretch left)
//! v_in ≤ a · (√(t_react² + 2 room / a) − t_react)
//! ```
//!
//! and pay-out the same way above `u_floor`, so that stopping a paying-out cable never
//! takes it below the floor.
//!
//! The cables are treated together ([`govern`]): when several reel in at once the body is
//! pulled too, and a cable's tension rises by more than its own winch's travel implies
//! (quasi-statically, on the paper robot, by about EA/(4 l) per metre reeled in by *any*
//! cable: only the internal-force direction stretches, equally in every cable), and
//! cables reeled in at different speeds throw the body about, which raises it further.
//! So every cable's reel-in is limited by the room of the tightest cable (all cables then
//! reel in alike), except a cable that is going slack (below `u_slack`, 3/4 of u_min),
//! which takes up its slack at its own limit. Pay-out is limited by each cable's own room
//! and by the slackest cable's allowance plus [`SPREAD`] (0.05 m/s: the paper scenarios
//! pay out at up to 0.07 m/s, the slackest cable at u_min allows 0.046 m/s), but an
//! overloaded cable (above u_max) may always pay out at its own limit. Tried and measured
//! (`tests/hold_worst_command.rs`): each cable by its own room only lets full reel-in of
//! all four reach 187 N after 20 ms (the slack bottom cables reel in faster than the top
//! ones); the reel-in speeds scaled to a common sum, 147 N; limiting pay-out by the
//! slackest cable too stops the body from yielding to the paper scenarios' push. At full reel-in (2.19 m/s on the paper robot) the stopping
//! distance is 0.18 m of cable, 5 kN of stretch: no hold can stop that within u_max; the
//! governor never lets a drive get there with a taut cable. On the paper robot (EA =
//! 20 kN, l ≈ 0.7 m, a = 13.1 m/s², t_react = 5 ms, u_limit = 125 N) it allows 0.19 m/s
//! of reel-in at 60 N, 0.10 m/s at 100 N, 0.029 m/s at 120 N and 0 from 125 N; the
//! paper's trajectories need below 0.05 m/s at tensions below 100 N.
//!
//! All of this is about a speed *relative to the cable's span*: the supervisor passes the
//! motion the plan and the measurements agree on ([`agreed_rates`], 0 outside Running)
//! and [`govern_moving`] applies the rules to each speed's departure from it, so a
//! trajectory that moves the body is not cut (docs/hardware-checklist.md, "The governor
//! on other robots").
//!
//! The governor trusts the load cell; a wrong reading makes it wrong, which is what the
//! plausibility checks are for ([`super::plausibility`]).

/// The governor's parameters ([`super::Config::governor`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GovernorConfig {
    /// Whether it acts. Off by default ([`super::Config::new`] knows no cable);
    /// [`super::Config::with_drive`] turns it on.
    pub enabled: bool,
    /// The cables' axial stiffness EA (N).
    pub axial_stiffness: f64,
    /// Reel-in stops short of this tension (N): u_max + 5 N by default, half the
    /// documented margin ([`super::TENSION_MARGIN`]); the other half is for what the body
    /// does meanwhile (a winch held still while its neighbours move, the drive's lag).
    pub u_limit: f64,
    /// Pay-out stops short of this tension (N): the slack threshold by default.
    pub u_floor: f64,
    /// A cable below this tension (N) reels in at its own limit, not the tightest
    /// cable's: it is taking up slack. Default 3/4 of u_min.
    pub u_slack: f64,
    /// A cable above this tension (N) pays out at its own limit, not the slackest
    /// cable's: it is overloaded. Default u_max.
    pub u_max: f64,
    /// The drives' deceleration limit (cable m/s²).
    pub deceleration: f64,
    /// Time from a load-cell reading to the drive decelerating (s): the reading's age,
    /// the report and the frame (three periods) and the drive's speed-loop time constant.
    pub reaction_time: f64,
    /// The cable length used when none is reported (m): the shortest the robot has (the
    /// stiffest cable, the conservative choice).
    pub length: f64,
}

/// The largest speed (m/s) whose stop fits `room` metres of stretch with deceleration
/// `a` after `t` seconds of reaction.
pub fn stopping_speed(room: f64, a: f64, t: f64) -> f64 {
    if !(room > 0.0 && a > 0.0) {
        return 0.0;
    }
    let t = t.max(0.0);
    a * ((t * t + 2.0 * room / a).sqrt() - t)
}

/// `speed` (m/s, positive pays out) limited for a cable of length `length` (m) reading
/// `force` (N). A non-finite force or length leaves the speed as it is (the force is not
/// trusted: the supervisor holds anyway); a non-finite speed gives 0.
pub fn governed(speed: f64, force: f64, length: f64, g: &GovernorConfig) -> f64 {
    if !speed.is_finite() {
        return 0.0;
    }
    if !g.enabled || !force.is_finite() {
        return speed;
    }
    let l = if length.is_finite() && length > 0.0 {
        length
    } else {
        g.length
    };
    let per_newton = l / g.axial_stiffness;
    if speed < 0.0 {
        let room = (g.u_limit - force) * per_newton;
        speed.max(-stopping_speed(room, g.deceleration, g.reaction_time))
    } else {
        let room = (force - g.u_floor) * per_newton;
        speed.min(stopping_speed(room, g.deceleration, g.reaction_time))
    }
}

/// How much faster than the slackest cable's allowance any cable may pay out (m/s): the
/// relative motion of the cables the body needs to move (the paper scenarios pay out at
/// up to 0.07 m/s), without letting a bad command drop the body onto slack cables
/// ([`govern`]).
pub const SPREAD: f64 = 0.05;

/// [`governed`] for all cables at once (module docs): `speeds` (m/s) limited in place,
/// each by its own cable's room and, reeling in, by the tightest trusted cable's
/// allowance (but a cable below `u_slack`, taking up slack), paying out, by the
/// slackest's plus [`SPREAD`]; each with its own length
/// (`lengths`, m; non-finite: the fallback). Untrusted cables (`trusted[i]` false) keep
/// their speed and do not count.
pub fn govern<const M: usize>(
    speeds: &mut [f64; M],
    forces: &[f64; M],
    trusted: &[bool; M],
    lengths: &[f64; M],
    g: &GovernorConfig,
) {
    if !g.enabled {
        return;
    }
    let (mut tightest, mut slackest) = (f64::NEG_INFINITY, f64::INFINITY);
    for i in 0..M {
        if trusted[i] && forces[i].is_finite() {
            tightest = tightest.max(forces[i]);
            slackest = slackest.min(forces[i]);
        }
    }
    if !tightest.is_finite() {
        return;
    }
    for i in 0..M {
        if trusted[i] {
            let v = governed(speeds[i], forces[i], lengths[i], g);
            speeds[i] = if v < 0.0 && forces[i] >= g.u_slack {
                v.max(governed(-f64::MAX, tightest, lengths[i], g))
            } else if v < 0.0 {
                // A cable about to go slack takes up its slack at its own limit.
                v
            } else if forces[i] > g.u_max {
                // An overloaded cable (above u_max) may always pay out at its own limit.
                v
            } else {
                let common = governed(f64::MAX, slackest, lengths[i], g) + SPREAD;
                v.min(common)
            };
        }
    }
}

/// [`govern`] relative to the spans' motion: each speed is limited as its difference from
/// its span's rate `span_rates[i]` (m/s, positive lengthening), which is what stretches or
/// slackens the cable. A command that follows the spans keeps its speed; the further it
/// departs from them, the more the cables' room limits it, as [`govern`] limits departures
/// from a body at rest. With every rate 0 (the hold: the body is to stay where it is) this
/// is [`govern`], bit for bit. A non-finite rate counts as 0; a speed the governor leaves
/// alone is returned unchanged. The supervisor passes [`agreed_rates`].
pub fn govern_moving<const M: usize>(
    speeds: &mut [f64; M],
    forces: &[f64; M],
    trusted: &[bool; M],
    lengths: &[f64; M],
    span_rates: &[f64; M],
    g: &GovernorConfig,
) {
    // A non-finite command is governed as it is (to 0 where trusted).
    let rate: [f64; M] = core::array::from_fn(|i| {
        if span_rates[i].is_finite() && speeds[i].is_finite() {
            span_rates[i]
        } else {
            0.0
        }
    });
    let mut relative: [f64; M] = core::array::from_fn(|i| speeds[i] - rate[i]);
    let before = relative;
    govern(&mut relative, forces, trusted, lengths, g);
    for i in 0..M {
        if relative[i].to_bits() != before[i].to_bits() {
            speeds[i] = relative[i] + rate[i];
        }
    }
}

/// The span rates the governor may let the cables follow (m/s): per cable the motion the
/// plan (`planned`, `d/dt l_i(x_d)` along the reference) and the measurements
/// (`measured`, the drive's speed plus the load cell's stretch rate) agree on — the smaller
/// of the two where they have the same sign, else 0 (also where either is not finite).
///
/// Neither alone will do. The measured motion alone lets a bad command throw the body
/// and then follow it (on the paper robot, full reel-in of the top cables with pay-out of
/// the bottom ones reaches 130.4 N after the hold, above u_max + 10 N); the plan alone
/// lets the cables follow a plan the body is not following (pushed 26 mm off it in the
/// paper mode, a bottom cable paid out to slack). docs/hardware-checklist.md, "Tension
/// governor".
pub fn agreed_rates<const M: usize>(planned: &[f64; M], measured: &[f64; M]) -> [f64; M] {
    core::array::from_fn(|i| {
        let (p, s) = (planned[i], measured[i]);
        if p.is_finite() && s.is_finite() && p * s > 0.0 {
            p.signum() * p.abs().min(s.abs())
        } else {
            0.0
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn paper() -> GovernorConfig {
        GovernorConfig {
            enabled: true,
            axial_stiffness: 20_000.0,
            u_limit: 125.0,
            u_floor: 7.5,
            u_slack: 11.25,
            u_max: 120.0,
            deceleration: 13.09,
            reaction_time: 5e-3,
            length: 0.7,
        }
    }

    #[test]
    fn the_numbers_of_the_module_docs() {
        let g = paper();
        let v = |u: f64| -governed(-10.0, u, 0.7, &g);
        assert!((v(60.0) - 0.19).abs() < 0.005, "{}", v(60.0));
        assert!((v(100.0) - 0.10).abs() < 0.005, "{}", v(100.0));
        assert!((v(120.0) - 0.029).abs() < 0.002, "{}", v(120.0));
        assert_eq!(v(125.0), 0.0);
        assert_eq!(v(500.0), 0.0);
        // Pay-out is limited above the floor the same way; a slack cable is not paid out.
        assert_eq!(governed(1.0, 7.0, 0.7, &g), 0.0);
        assert!(governed(1.0, 60.0, 0.7, &g) < 0.2);
        // Within the limits nothing changes.
        assert_eq!(governed(-0.03, 60.0, 0.7, &g), -0.03);
        assert_eq!(governed(0.03, 60.0, 0.7, &g), 0.03);
    }

    #[test]
    fn the_stop_from_the_governed_speed_fits_the_room() {
        // Integrate the stop: reaction at full speed, then the deceleration limit.
        let g = paper();
        for u in [15.0, 60.0, 100.0, 120.0, 124.0] {
            let v = -governed(-10.0, u, 0.7, &g);
            let travel = v * g.reaction_time + v * v / (2.0 * g.deceleration);
            let rise = travel * g.axial_stiffness / 0.7;
            assert!(u + rise <= g.u_limit + 1e-9, "u = {u}: {u} + {rise}");
        }
    }

    #[test]
    fn the_cables_are_limited_together() {
        let g = paper();
        // Cable 0 is the tightest: every taut cable's reel-in is limited as if it were;
        // each pay-out by its own cable's room and by the slackest cable's (8 N) allowance
        // plus SPREAD.
        let mut v = [-1.0, -1.0, 1.0, 1.0];
        govern(&mut v, &[120.0, 20.0, 60.0, 8.0], &[true; 4], &[0.7; 4], &g);
        let lim_in = -governed(-1.0, 120.0, 0.7, &g);
        assert!(lim_in > 0.0);
        let slackest_out = governed(f64::MAX, 8.0, 0.7, &g) + SPREAD;
        assert!(slackest_out < governed(1.0, 60.0, 0.7, &g));
        assert_eq!(
            v,
            [-lim_in, -lim_in, slackest_out, governed(1.0, 8.0, 0.7, &g)]
        );
        // A cable going slack (below u_slack) reels in at its own limit.
        let mut v = [-1.0, -1.0, 0.0, 0.0];
        govern(
            &mut v,
            &[120.0, 10.0, 60.0, 60.0],
            &[true; 4],
            &[0.7; 4],
            &g,
        );
        assert_eq!(v[1], governed(-1.0, 10.0, 0.7, &g));
        assert!(v[1] < v[0]);
        // An overloaded cable (above u_max) pays out at its own limit, not the slackest's.
        let mut v = [1.0, 0.0, 0.0, 0.0];
        govern(&mut v, &[124.0, 8.0, 60.0, 60.0], &[true; 4], &[0.7; 4], &g);
        assert_eq!(v[0], governed(1.0, 124.0, 0.7, &g));
        assert!(v[0] > governed(f64::MAX, 8.0, 0.7, &g) + SPREAD);
        // An untrusted cable neither counts nor is limited.
        let mut v = [-1.0, -1.0, 1.0, 1.0];
        govern(
            &mut v,
            &[f64::NAN, 20.0, 60.0, 60.0],
            &[false, true, true, true],
            &[0.7; 4],
            &g,
        );
        assert_eq!(v[0], -1.0);
        assert_eq!(v[1], governed(-1.0, 60.0, 0.7, &g));
        assert_eq!(
            v[2],
            governed(1.0, 60.0, 0.7, &g).min(governed(f64::MAX, 20.0, 0.7, &g) + SPREAD)
        );
    }

    #[test]
    fn off_or_untrusted_leaves_the_speed() {
        let mut g = paper();
        assert_eq!(governed(-2.0, f64::NAN, 0.7, &g), -2.0);
        assert_eq!(governed(f64::NAN, 60.0, 0.7, &g), 0.0);
        g.enabled = false;
        assert_eq!(governed(-2.0, 129.0, 0.7, &g), -2.0);
    }

    #[test]
    fn moving_with_the_spans_at_rest_is_the_plain_governor() {
        let g = paper();
        let forces = [120.0, 20.0, 60.0, 8.0];
        for v in [[-1.0, -1.0, 1.0, 1.0], [0.3, -0.02, f64::NAN, -2.0]] {
            let mut plain = v;
            govern(&mut plain, &forces, &[true; 4], &[0.7; 4], &g);
            let mut moving = v;
            govern_moving(&mut moving, &forces, &[true; 4], &[0.7; 4], &[0.0; 4], &g);
            assert_eq!(plain.map(f64::to_bits), moving.map(f64::to_bits));
            let mut nan_rates = v;
            govern_moving(
                &mut nan_rates,
                &forces,
                &[true; 4],
                &[0.7; 4],
                &[f64::NAN; 4],
                &g,
            );
            assert_eq!(plain.map(f64::to_bits), nan_rates.map(f64::to_bits));
        }
    }

    #[test]
    fn a_command_that_follows_the_spans_keeps_its_speed_and_a_departure_is_limited() {
        let g = paper();
        // Cable 0 near the limit, every cable at 15 N or more: at rest, reel-in of
        // 0.08 m/s and pay-out of 0.06 m/s are both cut.
        let forces = [118.0, 15.0, 60.0, 15.0];
        let v = [-0.08, 0.06, -0.08, 0.06];
        let mut at_rest = v;
        govern(&mut at_rest, &forces, &[true; 4], &[0.7; 4], &g);
        assert!(
            at_rest.iter().zip(&v).all(|(a, b)| a.abs() < b.abs()),
            "{at_rest:?}"
        );
        // The spans move that way: nothing is cut.
        let mut following = v;
        govern_moving(&mut following, &forces, &[true; 4], &[0.7; 4], &v, &g);
        assert_eq!(following, v);
        // Twice as fast as the spans: the departure is limited as a departure from rest.
        let fast = v.map(|x| 2.0 * x);
        let mut limited = fast;
        govern_moving(&mut limited, &forces, &[true; 4], &[0.7; 4], &v, &g);
        for i in 0..4 {
            assert!(
                (limited[i] - (v[i] + at_rest[i])).abs() < 1e-12,
                "{i}: {limited:?}"
            );
        }
    }

    #[test]
    fn the_agreed_rate_is_the_smaller_motion_of_the_same_sign() {
        let planned = [0.05, -0.05, 0.05, 0.0, f64::NAN, 0.05];
        let measured = [0.02, -0.08, -0.03, 0.04, 0.05, f64::INFINITY];
        assert_eq!(
            agreed_rates(&planned, &measured),
            [0.02, -0.05, 0.0, 0.0, 0.0, 0.0]
        );
    }
}
