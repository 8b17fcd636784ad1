#![no_std]
#![forbid(unsafe_code)]
#![doc = include_str!("../README.md")]

pub mod adaptation;
pub mod blocks;
pub mod closed_loop;
pub mod controller;
pub mod dob;
pub mod error;
pub mod fixed;
pub mod friction;
pub mod interpolant;
pub mod lanes;
pub mod low_speed;
pub mod lowpass;
pub mod lugre_observer;
pub mod motor;
pub mod pid;
pub mod presets;
pub mod quantisation;
pub mod real;
pub mod rtob;
pub mod sample;
pub mod sanitise;
pub mod scalar;
pub mod scaling;
pub mod sensor;
mod step_path;

pub use adaptation::{AdaptationParams, AdaptedFriction};
pub use closed_loop::{ClosedLoopConfig, ClosedLoopState, Inputs, Sample, Signal, StepInput};
pub use controller::{
    Compensation, ControlMode, ControllerConfig, ControllerInput, ControllerOutput,
    ControllerParams, ControllerState, Estimates,
};
pub use dob::{DobConfig, DobState, ObserverParams};
pub use error::ConfigError;
pub use fixed::{Fixed, Q24};
pub use friction::{DirectionFriction, FrictionModel, FrictionParams, Lugre};
pub use lanes::{LaneCounts, LaneMask, Lanes};
pub use low_speed::LowSpeed;
pub use lowpass::{LowpassConfig, LowpassState, Method};
pub use motor::{Electrical, MotorConfig, MotorParams, MotorState};
pub use pid::{PidConfig, PidParams, PidState};
pub use real::Real;
pub use rtob::RtobConfig;
pub use sample::{Field, ReadField};
pub use scalar::{Number, Scalar};
pub use scaling::Scaling;
pub use sensor::{SensorConfig, SensorParams, SensorState, VelocitySource};
