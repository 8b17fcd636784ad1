//! The lane-parallel kernel against the core, bit for bit, on randomised
//! parameters: every motor of a batch must produce exactly the samples (all
//! 20 fields) and the metrics of a single `ClosedLoopConfig::run` of its own
//! config, on 1 and 2 threads, at each SIMD width the CPU has (AVX-512 and AVX2).
//!
//! Each seed draws a population of motors that visits every case of the
//! plant the kernel mirrors or hands to the core: rest and stiction (drives
//! below the breakaway torque), breakaway, sliding both ways, reversals
//! (zero crossings, sticking or not), current saturation (limits below the
//! commanded current), plus seeded current and speed noise. Controllers:
//! torque mode, the velocity loop and the position loop around it (its speed
//! command limited or not), with every compensation (the LuGre observer
//! too, each motor its own bristles) and every zero-speed rule (the ramp,
//! the reference, the demand with its band given or not), the RTOB on
//! the DOB's filter or its own, zoh, bilinear and backward-difference
//! observers, asymmetric friction laws and models; the sensor exact or with
//! an encoder, the speed its difference or not, low-pass filtered or not, a
//! computation delay or none; the plant an ideal current source (Coulomb +
//! viscous, or with a Stribeck bump of any exponent), a current lag or a
//! voltage-driven armature with or without a supply limit, or LuGre
//! friction (each motor its own bristles, `sigma0` in [10, 500] N*m/rad,
//! `sigma1` in [0, 0.1] N*m*s/rad) with an ideal source or a lag, with 1, 3
//! or 10 substeps. The friction models are Coulomb + viscous or (in none, some or
//! all motors of a seed) have a Stribeck bump of their own velocity and
//! exponent. Some seeds adapt every motor's friction model (each its own
//! memory, band and speed). Some seeds add motors the kernel does not take
//! in their group (another plant, another sensor structure, another loop,
//! adaptation in a group that has none) to check that mixed batches stay
//! exact.
//! Some give the torque, the speed or angle
//! reference or the noise one series per motor (`Job::per_motor`) instead of
//! one shared series: each motor must then match the single run of its own.
#![allow(clippy::unwrap_used, clippy::indexing_slicing, clippy::panic)]

use stribeck_batch::{
    kernel, simulate, Accumulator, Field, Job, MetricOptions, MotorInputs, Recording, Reference,
    SimdLevel,
};
use stribeck_core::*;

/// splitmix64: a small deterministic generator for the draws.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    /// Uniform in [lo, hi).
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * ((self.next() >> 11) as f64 / (1u64 << 53) as f64)
    }
    fn chance(&mut self, p: f64) -> bool {
        self.uniform(0.0, 1.0) < p
    }
    fn pick<T: Copy>(&mut self, items: &[T]) -> T {
        items[(self.next() % items.len() as u64) as usize]
    }
}

const TS: f64 = 1e-4;

/// The structure shared by a batch (as `simulate_batch` shares it: one config,
/// per-motor values).
#[derive(Clone, Copy, Debug)]
struct Structure {
    mode: ControlMode,
    compensation: Compensation,
    friction_from_reference: bool,
    low_speed: LowSpeed,
    method: Method,
    shared_filter: bool,
    /// The sensor: an encoder, the speed as its difference, a low-pass, a
    /// computation delay.
    encoder: bool,
    difference: bool,
    speed_filter: bool,
    delay: bool,
    /// The plant's electrical model and friction law, and its substeps.
    plant: Plant,
    substeps: u32,
    /// The controllers adapt their friction model (each its own memory,
    /// band and speed).
    adapts: bool,
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Plant {
    /// Ideal current source, Coulomb + viscous: the whole-period step.
    Ideal,
    /// Ideal current source with a Stribeck bump: the substeps.
    Stribeck,
    Lag,
    Voltage,
    VoltageLimited,
    /// LuGre friction (its own bristles per motor), ideal source or lag.
    Lugre,
    LugreLag,
}

fn structure(rng: &mut Rng) -> Structure {
    let s = Structure {
        mode: rng.pick(&[
            ControlMode::None,
            ControlMode::None,
            ControlMode::Velocity,
            ControlMode::Position,
        ]),
        compensation: rng.pick(&[
            Compensation::None,
            Compensation::Model,
            Compensation::Dob,
            Compensation::DobRtob,
            Compensation::DobRtob,
            Compensation::Lugre,
        ]),
        // (under dob_rtob a low-speed extension, as "demand" and "lugre" are)
        friction_from_reference: rng.chance(0.15),
        low_speed: rng.pick(&[
            LowSpeed::Ramp,
            LowSpeed::Ramp,
            LowSpeed::Reference,
            LowSpeed::Demand,
        ]),
        method: rng.pick(&[
            Method::Zoh,
            Method::Zoh,
            Method::Bilinear,
            Method::BackwardDiff,
        ]),
        shared_filter: rng.chance(0.7),
        encoder: rng.chance(0.3),
        difference: rng.chance(0.2),
        speed_filter: rng.chance(0.2),
        delay: rng.chance(0.2),
        plant: rng.pick(&[
            Plant::Ideal,
            Plant::Ideal,
            Plant::Ideal,
            Plant::Stribeck,
            Plant::Lag,
            Plant::Voltage,
            Plant::VoltageLimited,
            Plant::Lugre,
            Plant::LugreLag,
        ]),
        substeps: rng.pick(&[1, 3, 10, 10]),
        adapts: rng.chance(0.2),
    };
    // "demand" follows the velocity loop; friction_from_reference is "reference"
    let low_speed = match s.low_speed {
        LowSpeed::Demand if s.mode == ControlMode::None || s.friction_from_reference => {
            LowSpeed::Ramp
        }
        rule => rule,
    };
    Structure { low_speed, ..s }
}

fn direction(rng: &mut Rng, coulomb: f64) -> DirectionFriction {
    DirectionFriction {
        coulomb,
        breakaway: coulomb,
        viscous: if rng.chance(0.2) {
            0.0
        } else {
            rng.uniform(0.0, 5e-5)
        },
    }
}

/// One motor's parameters; `odd` asks for something the kernel does not
/// take, `bump` for a friction model with a Stribeck bump (the plant's
/// friction stays Coulomb + viscous).
fn motor(
    rng: &mut Rng,
    s: &Structure,
    odd: bool,
    bump: bool,
) -> (MotorParams, ControllerParams, SensorParams) {
    let lugre =
        matches!(s.plant, Plant::Lugre | Plant::LugreLag) || s.compensation == Compensation::Lugre;
    // (LuGre friction needs Tc > 0: g(omega) divides its relaxation rate)
    // (and so does adaptation: the fit is normalised by the breakaway torque)
    let tc = if rng.chance(0.1) && !lugre && !s.adapts {
        0.0
    } else {
        rng.uniform(0.5e-3, 8e-3)
    };
    let asymmetric = rng.chance(0.4);
    let positive = direction(rng, tc);
    let negative = if asymmetric {
        let scale = rng.uniform(0.5, 1.5);
        direction(rng, tc * scale)
    } else {
        positive
    };
    let mut friction = FrictionParams {
        positive,
        negative,
        stribeck_velocity: 1.0,
        stribeck_exponent: 2.0,
        lugre: None,
    };
    let mut sensor = SensorParams {
        counts_per_revolution: if s.encoder {
            1000 + rng.next() as u32 % 20_000
        } else {
            0
        },
        velocity: if s.difference {
            VelocitySource::Difference
        } else {
            VelocitySource::Ideal
        },
        velocity_filter_cutoff: if s.speed_filter {
            rng.uniform(200.0, 3000.0)
        } else {
            0.0
        },
        computation_delay: s.delay,
    };
    // with a bump both ways (or one), each motor its own curve
    let mut plant = s.plant;
    let peak = |rng: &mut Rng| rng.uniform(1.0, 2.0);
    if plant != Plant::Ideal && rng.chance(0.5) || plant == Plant::Stribeck {
        friction.positive.breakaway = friction.positive.coulomb * peak(rng) + 1e-4;
        if rng.chance(0.7) {
            friction.negative.breakaway = friction.negative.coulomb * peak(rng);
        }
        friction.stribeck_velocity = rng.uniform(0.05, 3.0);
        friction.stribeck_exponent = rng.pick(&[2.0, 2.0, 1.0, 0.7, 3.5]);
    }
    let mut mode = s.mode;
    let mut adapts = s.adapts;
    if odd {
        match rng.next() % 5 {
            // another plant: the whole-period step among substeps, or
            // substeps of another electrical model
            0 if plant == Plant::Ideal => {
                friction.positive.breakaway = friction.positive.coulomb * 1.5 + 1e-4
            }
            0 if plant == Plant::Lag => plant = Plant::Voltage,
            // (a LuGre plant's odd one: the static law with a lag)
            0 => plant = Plant::Lag,
            1 => sensor.computation_delay = !s.delay,
            // a group of mixed sensors is not the kernel's
            2 => sensor.counts_per_revolution = if s.encoder { 0 } else { 4096 },
            // a group of adapting and fixed models is not the kernel's
            3 if tc > 0.0 => adapts = !s.adapts,
            // a group of mixed loops is not the kernel's
            _ if mode == ControlMode::Position => mode = ControlMode::Velocity,
            _ => mode = ControlMode::Position,
        }
    }
    let inertia = presets::INERTIA * rng.uniform(0.5, 2.0);
    let kt = presets::TORQUE_CONSTANT * rng.uniform(0.8, 1.2);
    let voltage = |supply_voltage| Electrical::Voltage {
        resistance: 1.2,
        inductance: 1e-3,
        back_emf_constant: kt,
        current_loop_bandwidth: 4000.0,
        supply_voltage,
    };
    if matches!(plant, Plant::Lugre | Plant::LugreLag) {
        friction.lugre = Some(Lugre {
            bristle_stiffness: rng.uniform(10.0, 500.0),
            bristle_damping: rng.uniform(0.0, 0.1),
        });
    }
    let electrical = match plant {
        Plant::Ideal | Plant::Stribeck | Plant::Lugre => Electrical::IdealCurrent,
        Plant::Lag | Plant::LugreLag => Electrical::CurrentLag {
            time_constant: rng.uniform(5e-5, 1e-3),
        },
        Plant::Voltage => voltage(f64::INFINITY),
        Plant::VoltageLimited => voltage(rng.uniform(0.3, 3.0)),
    };
    let m = MotorParams {
        inertia,
        torque_constant: kt,
        electrical,
        friction,
    };
    let model = if rng.chance(0.5) {
        friction
    } else {
        let (p, n) = (rng.uniform(0.7, 1.3), rng.uniform(0.7, 1.3));
        FrictionParams {
            positive: direction(rng, tc * p),
            negative: direction(rng, tc * n),
            ..friction
        }
    };
    // Ts > Tc in most directions of a bumped model, on a Stribeck velocity
    // of 0.03 to 50 rad/s (its table's end below and above the speeds reached)
    let mut bumped = |d: DirectionFriction| DirectionFriction {
        breakaway: if bump && rng.chance(0.8) {
            d.coulomb * rng.uniform(1.0, 3.0) + rng.uniform(2e-4, 4e-3)
        } else {
            d.coulomb
        },
        ..d
    };
    let (positive, negative) = (bumped(model.positive), bumped(model.negative));
    let mut model = FrictionParams {
        positive,
        negative,
        stribeck_velocity: if bump {
            10f64.powf(rng.uniform(-1.5, 1.7))
        } else {
            1.0
        },
        stribeck_exponent: if bump { rng.uniform(0.5, 4.0) } else { 2.0 },
        ..model
    };
    // the LuGre observer's bristles: the plant's, or its own
    if s.compensation == Compensation::Lugre && (model.lugre.is_none() || rng.chance(0.5)) {
        model.lugre = Some(Lugre {
            bristle_stiffness: rng.uniform(10.0, 500.0),
            bristle_damping: rng.uniform(0.0, 0.1),
        });
    }
    let cutoff = rng.uniform(50.0, 1500.0);
    let c = ControllerParams {
        mode,
        compensation: s.compensation,
        velocity_pid: PidParams {
            kp: rng.uniform(0.0, 0.05),
            ki: rng.uniform(0.0, 2.0),
            kd: rng.uniform(0.0, 1e-4),
            derivative_filter: rng.uniform(0.0, 2e-3),
            integral_limit: if rng.chance(0.5) {
                f64::INFINITY
            } else {
                rng.uniform(0.01, 0.5)
            },
        },
        position_pid: PidParams {
            kp: rng.uniform(0.0, 40.0),
            ki: rng.uniform(0.0, 20.0),
            kd: if rng.chance(0.5) {
                0.0
            } else {
                rng.uniform(0.0, 0.05)
            },
            derivative_filter: rng.uniform(0.0, 2e-3),
            integral_limit: if rng.chance(0.5) {
                f64::INFINITY
            } else {
                rng.uniform(0.1, 5.0)
            },
        },
        observer: ObserverParams {
            nominal_inertia: inertia * rng.uniform(0.8, 1.2),
            nominal_torque_constant: kt * rng.uniform(0.9, 1.1),
            cutoff,
            method: s.method,
        },
        reaction_cutoff: if s.shared_filter {
            None
        } else {
            Some(rng.uniform(50.0, 1500.0))
        },
        friction_model: model,
        zero_speed_band: rng.uniform(0.01, 0.5),
        friction_from_reference: s.friction_from_reference,
        low_speed: s.low_speed,
        // u_eps, A: the default (1 % of the breakaway current) or one of its own
        demand_band: if rng.chance(0.5) {
            None
        } else {
            Some(rng.uniform(1e-3, 0.05))
        },
        adaptation: adapts.then(|| {
            let band = rng.uniform(0.05, 1.0);
            AdaptationParams {
                memory: rng.uniform(0.02, 0.2),
                band,
                speed: band * rng.uniform(2.0, 20.0),
            }
        }),
        current_limit: if rng.chance(0.3) {
            f64::INFINITY
        } else {
            // low limits saturate the compensation and the PID
            rng.uniform(0.005, 0.5)
        },
        // a low limit saturates the position loop's command
        speed_limit: if rng.chance(0.5) {
            f64::INFINITY
        } else {
            rng.uniform(1.0, 40.0)
        },
    };
    (m, c, sensor)
}

fn build(
    (m, c, s): &(MotorParams, ControllerParams, SensorParams),
    substeps: u32,
) -> Result<ClosedLoopConfig<f64>, ConfigError> {
    Ok(ClosedLoopConfig {
        motor: MotorConfig::new(*m, TS, substeps)?,
        sensor: SensorConfig::new(s, TS)?,
        controller: ControllerConfig::new(c, TS)?,
    })
}

/// Pulses of external torque both ways, around the breakaway torques:
/// rest, stiction, breakaway, sliding, reversals with and without sticking.
fn torque(rng: &mut Rng, steps: usize) -> Vec<f64> {
    let mut tau = vec![0.0; steps];
    let mut k = rng.next() as usize % 200;
    while k < steps {
        let width = 50 + rng.next() as usize % 600;
        let level = rng.uniform(-0.02, 0.02);
        for t in tau.iter_mut().skip(k).take(width) {
            *t = level;
        }
        k += width + rng.next() as usize % 800;
    }
    tau
}

fn bits(m: &stribeck_batch::Metrics) -> Vec<u64> {
    m.values().iter().map(|v| v.to_bits()).collect()
}

/// Groups: in the kernel, of those with a bumped model, LuGre plants, a
/// low-speed extension and adaptation, and all.
fn check(seed: u64) -> [usize; 6] {
    let mut rng = Rng(seed);
    let s = structure(&mut rng);
    let motors = 1 + rng.next() as usize % 20;
    let steps = 500 + rng.next() as usize % 2500;
    let with_odd = rng.chance(0.25);
    // no model with a Stribeck bump, some, or every one
    let bumps = rng.pick(&[0.0, 0.5, 1.0]);
    let params: Vec<_> = (0..motors)
        .map(|_| {
            let odd = with_odd && rng.chance(0.2);
            let bump = rng.chance(bumps);
            motor(&mut rng, &s, odd, bump)
        })
        .collect();
    let noise = rng.chance(0.3);
    let follow = s.mode != ControlMode::None || rng.chance(0.3);
    // each signal shared (every motor motor 0's series) or one per motor
    let per_motor: [bool; 5] = core::array::from_fn(|_| rng.chance(0.25));
    let mut rows: [Vec<Vec<f64>>; 5] = Default::default();
    for m in 0..motors {
        let tau = torque(&mut rng, steps);
        let current: Vec<f64> = (0..steps)
            .map(|_| if noise { rng.uniform(-0.01, 0.01) } else { 0.0 })
            .collect();
        let speed: Vec<f64> = (0..steps)
            .map(|_| if noise { rng.uniform(-0.05, 0.05) } else { 0.0 })
            .collect();
        let amplitude = rng.uniform(-30.0, 30.0);
        let start = rng.next() as usize % steps;
        let omega_ref: Vec<f64> = (0..steps)
            .map(|k| if k >= start && follow { amplitude } else { 0.0 })
            .collect();
        // angle steps both ways (the position loop's reference)
        let (angle, at) = (rng.uniform(-3.0, 3.0), rng.next() as usize % steps);
        let theta_ref: Vec<f64> = (0..steps)
            .map(|k| if k >= at { angle } else { -0.5 * angle })
            .collect();
        for (j, row) in [tau, omega_ref, current, speed, theta_ref]
            .into_iter()
            .enumerate()
        {
            let row = if per_motor[j] || m == 0 {
                row
            } else {
                rows[j][0].clone()
            };
            rows[j].push(row);
        }
    }
    let own = |m: usize| {
        let [tau, omega_ref, current, speed, theta_ref] = &rows;
        Inputs {
            tau_ext: Signal::Series(&tau[m]),
            omega_ref: Signal::Series(&omega_ref[m]),
            theta_ref: Signal::Series(&theta_ref[m]),
            current_noise: Signal::Series(&current[m]),
            velocity_noise: Signal::Series(&speed[m]),
        }
    };
    let inputs = own(0);
    let flat: Vec<Vec<f64>> = rows.iter().map(|r| r.concat()).collect();
    let given = |j: usize| per_motor[j].then_some(flat[j].as_slice());
    let per_motor = MotorInputs {
        tau_ext: given(0),
        omega_ref: given(1),
        theta_ref: given(4),
        current_noise: given(2),
        velocity_noise: given(3),
    };
    let configure = |m: usize| build(&params[m], s.substeps);
    let options = MetricOptions {
        ts: TS,
        at: Some(rng.next() as usize % steps),
        settling_band: 0.02,
    };
    let fields: Vec<Field> = Field::ALL.to_vec();
    // the singles, and how many groups the kernel takes
    let mut singles = Vec::new();
    for m in 0..motors {
        let config = configure(m).unwrap();
        let mut state = ClosedLoopState::default();
        let mut samples = Vec::new();
        let inputs = own(m);
        let mut acc = Accumulator::new(options, Reference::of(&inputs, steps));
        config
            .run(&mut state, steps, &inputs, |k, x| {
                acc.record(k, x);
                samples.push(*x);
            })
            .unwrap();
        singles.push((samples, acc.finish()));
    }
    let configs: Vec<_> = (0..motors).map(|m| configure(m).unwrap()).collect();
    let groups: Vec<_> = configs.chunks(kernel::GROUP_SIZE).collect();
    let fast = groups.iter().filter(|g| kernel::takes(g)).count();
    let bumped =
        |g: &&[ClosedLoopConfig<f64>]| g.iter().any(|c| c.controller.friction_model().has_stribeck);
    let fast_bumped = groups
        .iter()
        .filter(|g| bumped(g) && kernel::takes(g))
        .count();
    let lugre = |g: &&[ClosedLoopConfig<f64>]| g.iter().any(|c| c.motor.lugre_plant().is_some());
    let fast_lugre = groups
        .iter()
        .filter(|g| lugre(g) && kernel::takes(g))
        .count();
    let extended = |g: &&[ClosedLoopConfig<f64>]| g.iter().any(|c| c.controller.is_extended());
    let fast_extended = groups
        .iter()
        .filter(|g| extended(g) && kernel::takes(g))
        .count();
    let adapting = |g: &&[ClosedLoopConfig<f64>]| g.iter().any(|c| c.controller.adapts());
    let fast_adapting = groups
        .iter()
        .filter(|g| adapting(g) && kernel::takes(g))
        .count();
    // the widest level this CPU has on one thread, AVX2 on two (with
    // AVX-512, both widths of the kernel; the same bits at each)
    let levels = [SimdLevel::available(), SimdLevel::Avx2];
    for (threads, simd) in [1, 2].into_iter().zip(levels) {
        let job = Job {
            motors,
            steps,
            inputs,
            per_motor,
            metrics: options,
            threads,
            on_divergence: stribeck_batch::OnDivergence::Stop,
            simd,
        };
        // metrics alone (the record-free kernel) and with every field recorded
        let alone = simulate(&job, configure, None).unwrap();
        assert_eq!(alone.simd, simd.on_this_cpu());
        let mut out = vec![vec![f64::NAN; motors * steps]; fields.len()];
        let recording = Recording {
            fields: fields.clone(),
            rows: out.iter_mut().map(|v| v.as_mut_slice()).collect(),
        };
        let recorded = simulate(&job, configure, Some(recording)).unwrap();
        for (m, (samples, metrics)) in singles.iter().enumerate() {
            for (j, field) in fields.iter().enumerate() {
                let row = &out[j][m * steps..(m + 1) * steps];
                for (k, (got, x)) in row.iter().zip(samples).enumerate() {
                    let want = x.get(*field);
                    assert!(
                        got.to_bits() == want.to_bits(),
                        "seed {seed} motor {m} {field:?} step {k}: {got:e} != {want:e} ({s:?}, {:?})",
                        params[m]
                    );
                }
            }
            assert_eq!(
                bits(&alone.metrics[m]),
                bits(metrics),
                "seed {seed} motor {m}"
            );
            assert_eq!(
                bits(&recorded.metrics[m]),
                bits(metrics),
                "seed {seed} motor {m}"
            );
        }
    }
    [
        fast,
        fast_bumped,
        fast_lugre,
        fast_extended,
        fast_adapting,
        groups.len(),
    ]
}

#[test]
fn kernel_is_bit_identical_to_the_core_on_random_motors() {
    // fewer in a debug build (CI's `cargo test`: 4 to 10 s a seed there,
    // with the lanes' code unoptimised), ten times as many with --release;
    // the even and the odd seeds on two threads side by side (the debug
    // build's longest test), their counts summed
    let seeds = if cfg!(debug_assertions) { 24 } else { 240 };
    let half = |parity: u64| {
        let mut counts = [0; 6];
        for seed in (parity..seeds).step_by(2) {
            for (total, n) in counts.iter_mut().zip(check(seed)) {
                *total += n;
            }
        }
        counts
    };
    let halves = std::thread::scope(|s| {
        let odd = s.spawn(|| half(1));
        let even = half(0);
        (even, odd.join())
    });
    let (even, odd) = match halves {
        (even, Ok(odd)) => (even, odd),
        (_, Err(panic)) => std::panic::resume_unwind(panic),
    };
    let counts: [usize; 6] = core::array::from_fn(|k| even[k] + odd[k]);
    let [fast, fast_bumped, fast_lugre, fast_extended, fast_adapting, all] = counts;
    eprintln!(
        "{fast} of {all} groups took the kernel, {fast_bumped} with a Stribeck bump in the \
         model, {fast_lugre} with LuGre plants, {fast_extended} with a low-speed extension, \
         {fast_adapting} adapting"
    );
    // most groups must have gone through the kernel, or this tests nothing;
    // models with a Stribeck bump among them
    if kernel::available() {
        assert!(
            fast * 10 >= all * 7,
            "{fast} of {all} groups took the kernel"
        );
        assert!(
            fast_bumped * 3 >= fast,
            "{fast_bumped} of {fast} groups in the kernel had a Stribeck model"
        );
        assert!(
            fast_lugre * 10 >= fast,
            "{fast_lugre} of {fast} groups in the kernel had LuGre plants"
        );
        assert!(
            fast_extended * 5 >= fast,
            "{fast_extended} of {fast} groups in the kernel had a low-speed extension"
        );
        assert!(
            fast_adapting > 0,
            "no group in the kernel adapted its friction model"
        );
    }
}

#[test]
fn the_benchmark_scenario_takes_the_kernel() {
    let motor = presets::table1_motor();
    let controller = ControllerParams {
        velocity_pid: PidParams::off(),
        position_pid: PidParams::off(),
        ..presets::table1_controller(ControlMode::None, Compensation::DobRtob)
    };
    let configs: Vec<_> = (0..kernel::GROUP_SIZE)
        .map(|m| {
            let j = presets::INERTIA * (0.8 + 0.05 * m as f64);
            let m = MotorParams {
                inertia: j,
                ..motor
            };
            let mut c = controller;
            c.observer.nominal_inertia = j;
            build(&(m, c, SensorParams::default()), 10).unwrap()
        })
        .collect();
    assert_eq!(kernel::takes(&configs), kernel::available());
    // a friction model with a Stribeck bump (the plant's still Coulomb +
    // viscous), in one motor of the group or in every one
    let mut bumped = controller;
    let model = &mut bumped.friction_model;
    model.positive.breakaway = 1.6 * model.positive.coulomb;
    model.negative.breakaway = 1.3 * model.negative.coulomb;
    model.stribeck_velocity = 0.8;
    let with_bump = |c: &ClosedLoopConfig<f64>| ClosedLoopConfig {
        controller: ControllerConfig::new(&bumped, TS).unwrap(),
        ..*c
    };
    let mut one = configs.clone();
    one[7] = with_bump(&one[7]);
    assert!(one[7].controller.friction_model().has_stribeck);
    assert_eq!(kernel::takes(&one), kernel::available());
    let every: Vec<_> = configs.iter().map(with_bump).collect();
    assert_eq!(kernel::takes(&every), kernel::available());
    // the position loop too, and a group that mixes loops is not taken
    let mut position = ControllerParams {
        position_pid: PidParams {
            kp: 20.0,
            ..PidParams::off()
        },
        ..presets::table1_controller(ControlMode::Position, Compensation::DobRtob)
    };
    position.speed_limit = 30.0;
    let mut loops: Vec<_> = (0..kernel::GROUP_SIZE)
        .map(|_| build(&(motor, position, SensorParams::default()), 10).unwrap())
        .collect();
    assert_eq!(kernel::takes(&loops), kernel::available());
    loops[5] = configs[5];
    assert!(!kernel::takes(&loops));
    let mut encoder = configs.clone();
    encoder[3].sensor = SensorConfig::new(
        &SensorParams {
            counts_per_revolution: 1000,
            ..SensorParams::default()
        },
        TS,
    )
    .unwrap();
    assert!(!kernel::takes(&encoder));
}

/// LuGre plants take the kernel under `dob_rtob` (the first group) and
/// under the LuGre observer with the `"demand"` rule (the last three
/// motors), both bit for bit, the bristle state recorded; with adaptation
/// too.
#[test]
fn lugre_plants_and_lugre_observers_take_the_kernel_bit_for_bit() {
    let params: Vec<_> = (0..kernel::GROUP_SIZE + 3)
        .map(|m| {
            let mut motor = MotorParams {
                inertia: presets::INERTIA * (0.8 + 0.03 * m as f64),
                ..presets::lugre_table1_motor()
            };
            if let Some(bristles) = &mut motor.friction.lugre {
                bristles.bristle_stiffness *= 1.0 + 0.1 * m as f64;
            }
            let compensation = if m < kernel::GROUP_SIZE {
                Compensation::DobRtob
            } else {
                Compensation::Lugre
            };
            let controller = ControllerParams {
                low_speed: if m < kernel::GROUP_SIZE {
                    LowSpeed::Ramp
                } else {
                    LowSpeed::Demand
                },
                ..presets::lugre_table1_controller(ControlMode::Velocity, compensation)
            };
            (motor, controller, SensorParams::default())
        })
        .collect();
    let configs: Vec<_> = params.iter().map(|p| build(p, 10).unwrap()).collect();
    assert!(configs.iter().all(|c| c.motor.lugre_plant().is_some()));
    assert_eq!(
        kernel::takes(&configs[..kernel::GROUP_SIZE]),
        kernel::available()
    );
    assert_eq!(
        kernel::takes(&configs[kernel::GROUP_SIZE..]),
        kernel::available()
    );
    let (motor, controller, sensor) = params[kernel::GROUP_SIZE];
    let adapting = ControllerParams {
        adaptation: Some(AdaptationParams {
            memory: 0.05,
            band: 0.5,
            speed: 5.0,
        }),
        ..controller
    };
    let adapting = build(&(motor, adapting, sensor), 10).unwrap();
    assert_eq!(kernel::takes(&[adapting]), kernel::available());
    let steps = 3000;
    let mut rng = Rng(7);
    let tau = torque(&mut rng, steps);
    let omega_ref: Vec<f64> = (0..steps)
        .map(|k| if k > 1000 { 5.0 } else { 0.0 })
        .collect();
    let inputs = Inputs {
        tau_ext: Signal::Series(&tau),
        omega_ref: Signal::Series(&omega_ref),
        ..Inputs::default()
    };
    let samples = recorded_runs_match_the_core(&params, &configs, steps, &inputs);
    for (m, (samples, recorded)) in samples.iter().enumerate() {
        assert!(
            samples.iter().any(|x| x.z != 0.0),
            "motor {m}: the bristles moved"
        );
        let z = &recorded[Field::Z.index()];
        assert!(z.iter().any(|z| *z != 0.0), "motor {m}: z recorded");
    }
}

/// Adapting controllers (the `"demand"` rule, models 30 % off the plants'
/// friction, each motor its own inertia and friction) take the kernel and
/// match the core bit for bit, the adapted estimates recorded at every step;
/// and the fit does what it is for: after running both ways, every
/// motor's adapted Coulomb friction is closer to its plant's than its model
/// started (within 30 % of the error it started with; 0.02 % forward and
/// 3 to 5 % backward after this run), in both directions.
#[test]
fn adapting_groups_take_the_kernel_bit_for_bit_and_learn_the_friction() {
    let motors = kernel::GROUP_SIZE + 5;
    let params: Vec<_> = (0..motors)
        .map(|m| {
            let scale = 0.7 + 0.03 * m as f64;
            let mut motor = presets::table1_motor();
            motor.inertia *= scale;
            let f = &mut motor.friction;
            f.positive.coulomb *= scale;
            f.positive.breakaway = 1.4 * f.positive.coulomb;
            f.negative.coulomb *= 1.2 * scale;
            f.negative.breakaway = 1.3 * f.negative.coulomb;
            let mut controller = ControllerParams {
                low_speed: LowSpeed::Demand,
                adaptation: Some(AdaptationParams {
                    memory: 0.05 + 0.002 * m as f64,
                    band: 0.2,
                    speed: 4.0,
                }),
                ..presets::table1_controller(ControlMode::Velocity, Compensation::DobRtob)
            };
            controller.observer.nominal_inertia = motor.inertia;
            let model = &mut controller.friction_model;
            *model = motor.friction;
            // Tc and B off, the Stribeck excess Ts - Tc right (the fit
            // takes it as known)
            for d in [&mut model.positive, &mut model.negative] {
                let excess = d.breakaway - d.coulomb;
                d.coulomb *= 1.3;
                d.breakaway = d.coulomb + excess;
                d.viscous *= 1.3;
            }
            (motor, controller, SensorParams::default())
        })
        .collect();
    let configs: Vec<_> = params.iter().map(|p| build(p, 10).unwrap()).collect();
    assert!(configs.iter().all(|c| c.controller.adapts()));
    for group in configs.chunks(kernel::GROUP_SIZE) {
        assert_eq!(kernel::takes(group), kernel::available());
    }
    // (the table's velocity loop takes 0.2 s to reach the speed)
    let steps = 12_000;
    let omega_ref: Vec<f64> = (0..steps)
        .map(|k| if k < 4800 { 3.0 } else { -3.0 })
        .collect();
    let inputs = Inputs {
        omega_ref: Signal::Series(&omega_ref),
        ..Inputs::default()
    };
    let runs = recorded_runs_match_the_core(&params, &configs, steps, &inputs);
    for (m, (_, recorded)) in runs.iter().enumerate() {
        let (plant, model) = (&params[m].0.friction, &params[m].1.friction_model);
        for (field, truth, start) in [
            (
                Field::CoulombHat,
                plant.positive.coulomb,
                model.positive.coulomb,
            ),
            (
                Field::CoulombHatNegative,
                plant.negative.coulomb,
                model.negative.coulomb,
            ),
        ] {
            let learnt = *recorded[field.index()].last().unwrap();
            assert!(
                (learnt - truth).abs() < 0.3 * (start - truth).abs(),
                "motor {m} {field:?}: {learnt} from {start}, the plant's {truth}"
            );
        }
    }
}

/// Runs `configs` (built from `params` with 10 substeps) as one batch on two
/// threads, every field recorded, and checks every motor's record against
/// the single run of its config bit for bit; returns each motor's samples of
/// the single run and the batch's rows (row `f.index()` is field `f`).
fn recorded_runs_match_the_core(
    params: &[(MotorParams, ControllerParams, SensorParams)],
    configs: &[ClosedLoopConfig<f64>],
    steps: usize,
    inputs: &Inputs<'_>,
) -> Vec<(Vec<Sample>, Vec<Vec<f64>>)> {
    let fields: Vec<Field> = Field::ALL.to_vec();
    let motors = params.len();
    let mut out = vec![vec![f64::NAN; motors * steps]; fields.len()];
    let recording = Recording {
        fields: fields.clone(),
        rows: out.iter_mut().map(|v| v.as_mut_slice()).collect(),
    };
    let job = Job {
        motors,
        steps,
        inputs: *inputs,
        per_motor: Default::default(),
        metrics: MetricOptions {
            ts: TS,
            at: None,
            settling_band: 0.02,
        },
        threads: 2,
        on_divergence: stribeck_batch::OnDivergence::Stop,
        simd: SimdLevel::default(),
    };
    simulate(&job, |m| build(&params[m], 10), Some(recording)).unwrap();
    let mut runs = Vec::new();
    for (m, config) in configs.iter().enumerate() {
        let mut state = ClosedLoopState::default();
        let mut samples = Vec::new();
        config
            .run(&mut state, steps, inputs, |_, x| samples.push(*x))
            .unwrap();
        let mut recorded = Vec::new();
        for (j, field) in fields.iter().enumerate() {
            let row = &out[j][m * steps..(m + 1) * steps];
            for (k, (got, x)) in row.iter().zip(&samples).enumerate() {
                assert_eq!(
                    got.to_bits(),
                    x.get(*field).to_bits(),
                    "motor {m} {field:?} step {k}"
                );
            }
            recorded.push(row.to_vec());
        }
        runs.push((samples, recorded));
    }
    runs
}
