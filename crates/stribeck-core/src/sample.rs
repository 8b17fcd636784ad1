//! What a closed loop records per control period: [`Sample`], and the table
//! of its signals, [`Field`].
//!
//! Both are generated from one list (name, unit, meaning, in recording
//! order), so the struct, the names the Python face shows
//! (`stribeck.SimulationResult`, `stribeck._native.SIGNALS`), the batch
//! engine's recordable signals and their order cannot drift apart.

/// Generates [`Sample`] (one `f64` per signal) and [`Field`] (one variant
/// per signal) from the list of signals.
macro_rules! signals {
    ($($(#[doc = $doc:literal])* $variant:ident => $field:ident [$unit:literal];)*) => {
        /// Everything recorded for one control period, SI units (see [`Field`]
        /// for the table of its signals).
        #[derive(Clone, Copy, Debug, Default, PartialEq)]
        #[repr(C)]
        pub struct Sample {
            $($(#[doc = $doc])* #[doc = concat!("\n\nUnit: ", $unit, ".")] pub $field: f64,)*
        }

        /// A signal of [`Sample`]: the recorded-signal table, in recording order
        /// ([`Field::ALL`]), with each signal's name ([`Field::name`], the
        /// attribute of `stribeck.SimulationResult`) and SI unit ([`Field::unit`]).
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
        #[repr(u8)]
        pub enum Field {
            $($(#[doc = $doc])* #[doc = concat!("\n\nName `", stringify!($field), "`, unit ", $unit, ".")] $variant,)*
        }

        impl Field {
            /// Every signal, in recording order (`ALL[f.index()] == f`).
            pub const ALL: [Field; Field::COUNT] = [$(Field::$variant),*];

            /// Number of signals.
            pub const COUNT: usize = [$(stringify!($field)),*].len();

            /// Its name: the field of [`Sample`] and of `stribeck.SimulationResult`.
            pub const fn name(self) -> &'static str {
                match self {
                    $(Field::$variant => stringify!($field),)*
                }
            }

            /// Its SI unit (`"rad"`, `"rad/s"`, `"A"`, `"N*m"`, `"N*m*s/rad"`).
            pub const fn unit(self) -> &'static str {
                match self {
                    $(Field::$variant => $unit,)*
                }
            }
        }

        impl Field {
            /// `reader.read(get)`, `get(&sample)` being this signal's value:
            /// one match here, and a `get` of its own type per signal, so a
            /// loop over samples inside `read` is compiled per signal with
            /// the field's offset fixed ([`Sample::get`] in the loop would
            /// be a jump through a table per value).
            #[inline(always)]
            pub fn read<R: ReadField>(self, reader: R) -> R::Output {
                match self {
                    $(Field::$variant => reader.read(|s: &Sample| s.$field),)*
                }
            }
        }

        impl Sample {
            /// The value of signal `f`.
            #[inline(always)]
            pub const fn get(&self, f: Field) -> f64 {
                match f {
                    $(Field::$variant => self.$field,)*
                }
            }

            /// Every signal's value, in [`Field::ALL`] order (`values()[f.index()] == get(f)`).
            #[inline(always)]
            pub const fn values(&self) -> [f64; Field::COUNT] {
                [$(self.$field),*]
            }
        }
    };
}

signals! {
    /// True angle.
    Theta => theta ["rad"];
    /// True speed.
    Omega => omega ["rad/s"];
    /// Measured angle.
    ThetaMeas => theta_meas ["rad"];
    /// Measured speed.
    OmegaMeas => omega_meas ["rad/s"];
    /// Current command after saturation.
    IRef => i_ref ["A"];
    /// Armature current at `t`.
    Current => current ["A"];
    /// DOB estimate of the disturbance torque.
    TauDisHat => tau_dis_hat ["N*m"];
    /// RTOB estimate of the external torque.
    TauExtHat => tau_ext_hat ["N*m"];
    /// True friction torque at `t`.
    TauFric => tau_fric ["N*m"];
    /// Applied external torque.
    TauExt => tau_ext ["N*m"];
    /// Velocity-PID proportional part of the command.
    P => p ["A"];
    /// Velocity-PID integral part.
    I => i ["A"];
    /// Velocity-PID derivative part.
    D => d ["A"];
    /// Friction-compensation part of the command.
    Compensation => compensation ["A"];
    /// Speed reference the velocity loop followed.
    OmegaRef => omega_ref ["rad/s"];
    /// The controller's Coulomb friction for `omega > 0` (adapted, or the model's).
    CoulombHat => coulomb_hat ["N*m"];
    /// The same for `omega < 0` (magnitude).
    CoulombHatNegative => coulomb_hat_negative ["N*m"];
    /// The controller's viscous coefficient for `omega > 0`.
    ViscousHat => viscous_hat ["N*m*s/rad"];
    /// The same for `omega < 0`.
    ViscousHatNegative => viscous_hat_negative ["N*m*s/rad"];
    /// LuGre bristle deflection at `t` (0 for the static friction law).
    Z => z ["rad"];
}

/// What [`Field::read`] hands a signal's getter to.
pub trait ReadField {
    /// What reading gives.
    type Output;
    /// Reads with `get`, the signal's value of a sample.
    fn read(self, get: impl Fn(&Sample) -> f64 + Copy) -> Self::Output;
}

impl Field {
    /// Its position in [`Field::ALL`] (and in [`Sample::values`]).
    #[inline(always)]
    pub const fn index(self) -> usize {
        self as usize
    }

    /// The signal called `name`, if any.
    pub fn parse(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|f| f.name() == name)
    }
}

impl Sample {
    /// Sets the controller's friction estimate fields.
    #[inline(always)]
    pub fn with_friction_estimate(mut self, f: &crate::adaptation::AdaptedFriction) -> Self {
        let ([cp, cn], [vp, vn]) = (f.coulomb, f.viscous);
        self.coulomb_hat = cp;
        self.coulomb_hat_negative = cn;
        self.viscous_hat = vp;
        self.viscous_hat_negative = vn;
        self
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A sample whose signal `j` holds `j + 1`.
    fn numbered() -> Sample {
        let mut s = Sample::default();
        for (j, f) in Field::ALL.into_iter().enumerate() {
            let v = (j + 1) as f64;
            match f {
                Field::Theta => s.theta = v,
                Field::Omega => s.omega = v,
                Field::ThetaMeas => s.theta_meas = v,
                Field::OmegaMeas => s.omega_meas = v,
                Field::IRef => s.i_ref = v,
                Field::Current => s.current = v,
                Field::TauDisHat => s.tau_dis_hat = v,
                Field::TauExtHat => s.tau_ext_hat = v,
                Field::TauFric => s.tau_fric = v,
                Field::TauExt => s.tau_ext = v,
                Field::P => s.p = v,
                Field::I => s.i = v,
                Field::D => s.d = v,
                Field::Compensation => s.compensation = v,
                Field::OmegaRef => s.omega_ref = v,
                Field::CoulombHat => s.coulomb_hat = v,
                Field::CoulombHatNegative => s.coulomb_hat_negative = v,
                Field::ViscousHat => s.viscous_hat = v,
                Field::ViscousHatNegative => s.viscous_hat_negative = v,
                Field::Z => s.z = v,
            }
        }
        s
    }

    #[test]
    fn every_signal_has_its_own_slot_in_table_order() {
        let s = numbered();
        let values = s.values();
        assert_eq!(values.len(), Field::COUNT);
        for (j, f) in Field::ALL.into_iter().enumerate() {
            assert_eq!(f.index(), j);
            assert_eq!(s.get(f), (j + 1) as f64, "{}", f.name());
            assert_eq!(values[j], s.get(f));
        }
    }

    #[test]
    fn read_hands_over_the_signals_own_getter() {
        struct Of<'a>(&'a Sample);
        impl ReadField for Of<'_> {
            type Output = f64;
            fn read(self, get: impl Fn(&Sample) -> f64 + Copy) -> f64 {
                get(self.0)
            }
        }
        let s = numbered();
        for (j, f) in Field::ALL.into_iter().enumerate() {
            assert_eq!(f.read(Of(&s)), (j + 1) as f64, "{}", f.name());
        }
    }

    #[test]
    fn names_parse_back_and_are_distinct() {
        for f in Field::ALL {
            assert_eq!(Field::parse(f.name()), Some(f));
            assert!(!f.unit().is_empty());
        }
        let mut names: [&str; Field::COUNT] = Field::ALL.map(Field::name);
        names.sort_unstable();
        assert!(names.windows(2).all(|w| w[0] != w[1]));
        assert_eq!(Field::parse("omega "), None);
        assert_eq!(Field::parse(""), None);
        assert_eq!(Field::ALL.first().map(|f| f.name()), Some("theta"));
        assert_eq!(Field::ALL.last().map(|f| f.name()), Some("z"));
    }
}
