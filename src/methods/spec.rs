//! The vocabulary of the method table: a method's [`Family`], where it [`Runs`], how its parameters resolve
//! ([`ResolveInput`] → [`Resolved`] with a [`Driver`]) and its table line ([`MethodInfo`]). Method files import
//! this module; [`crate::methods::table`] imports the method files.

use super::BaselineMethod;
use crate::scaling::laws::{Combine, LawGains, TimeScalingLaw};
use serde::de::DeserializeOwned;
use std::sync::Arc;

/// Which input of the shared controller a method changes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Family {
    /// changes nothing: α = 1 (the nominal references `nominal` and `ns`)
    Reference,
    /// the trajectory clock α
    Clock,
    /// the impedance set-point
    SetPoint,
    /// the activation of the null-space criterion torque
    NullSpaceActivation,
}

impl Family {
    pub fn describe(self) -> &'static str {
        match self {
            Family::Reference => "reference",
            Family::Clock => "clock",
            Family::SetPoint => "set-point",
            Family::NullSpaceActivation => "null-space activation",
        }
    }
}

/// On which experiments a method runs; the reason is shown when a file asks for another combination.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Runs {
    Everywhere,
    /// only without `[hierarchy]`
    SingleTaskOnly(&'static str),
    /// only with `[hierarchy]`
    HierarchyOnly(&'static str),
}

/// Builds a fresh baseline for a robot with n joints and an m-dimensional primary task.
pub type BaselineFactory = Arc<dyn Fn(usize, usize) -> Box<dyn BaselineMethod> + Send + Sync>;

/// What a method does at run time, with its parameters resolved.
#[derive(Clone)]
pub enum Driver {
    /// α = 1; `criterion` says whether the auxiliary levels are driven (`ns`) or only damped (`nominal`)
    Reference { criterion: bool },
    /// a time-scaling law; on a hierarchy one α per auxiliary level, combined by `combine` (None: the file's rule)
    Law {
        law: Arc<dyn TimeScalingLaw>,
        gains: LawGains,
        combine: Option<Combine>,
    },
    /// a baseline that decides one input per step
    Baseline(BaselineFactory),
    /// α ≡ c with c ∈ [α_min, 1] found so that the cycle time equals the reference's (regula falsi on runs)
    Matched {
        reference: Box<Driver>,
        reference_name: String,
        /// cycle-time tolerance \[s\]
        tol: f64,
        /// the clock rule in rests of the constant's runs (None: the experiment's `scaling.in_rests`)
        in_rests: Option<crate::control::path::RestClock>,
    },
    /// α(τ) of an open-loop schedule over the nominal timeline (what the oracle evaluates)
    Schedule(Arc<crate::scaling::schedule::Schedule>),
    /// the manifold floor and the run at α ≡ α_min (`crate::run::floor`)
    Floor {
        /// `scaling.alpha_min` [-]
        alpha_min: f64,
        params: crate::methods::floor_params::FloorParams,
    },
    /// the offline optimum over schedules at a cycle-time budget (`crate::run::oracle`)
    Oracle {
        /// the reference whose cycle time is the budget (None: `params.budget`) and whose realized α(τ) is
        /// the search's start
        reference: Box<Driver>,
        reference_name: String,
        params: crate::methods::oracle_params::OracleParams,
    },
}

/// Resolves another method of the same experiment by name.
pub type ResolveOther<'a> = dyn Fn(&str) -> Result<(MethodInfo, Driver), String> + 'a;

/// Everything a method's `resolve` may read.
pub struct ResolveInput<'a> {
    /// the name of the method being resolved (one resolver may serve several entries)
    pub name: &'a str,
    /// the method's parameter table (`params_key` of its entry), None if the file has none
    pub table: Option<&'a toml::Value>,
    /// `scaling.alpha_min`
    pub alpha_min: f64,
    /// `scaling.filter_time_constant` \[s\]
    pub filter_time_constant: f64,
    /// control period \[s\]
    pub dt: f64,
    /// nominal duration of the path (cycle time at α ≡ 1) \[s\]
    pub nominal_duration: f64,
    /// resolve another method of the same experiment (the reference of `constant_matched`)
    pub other: &'a ResolveOther<'a>,
}

/// A method with its parameters resolved; `params` is what the results record.
pub struct Resolved {
    pub driver: Driver,
    pub params: serde_json::Value,
}

/// One line of the method table.
#[derive(Clone, Copy)]
pub struct MethodInfo {
    pub name: &'static str,
    pub family: Family,
    /// legend label in figures
    pub label: &'static str,
    /// colour in figures (no two methods share one)
    pub colour: (u8, u8, u8),
    /// one line: what it is, with its equation or source
    pub doc: &'static str,
    /// dotted key of the parameter table it reads (None: no parameters)
    pub params_key: Option<&'static str>,
    pub runs: Runs,
    pub resolve: fn(&ResolveInput) -> Result<Resolved, String>,
    /// its parameters with their defaults, for `tsbench list`
    pub defaults: fn() -> String,
}

impl std::fmt::Debug for MethodInfo {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("MethodInfo")
            .field("name", &self.name)
            .field("family", &self.family)
            .finish()
    }
}

impl MethodInfo {
    pub fn runs_on(&self, hierarchy: bool) -> Result<(), &'static str> {
        match (self.runs, hierarchy) {
            (Runs::SingleTaskOnly(why), true) | (Runs::HierarchyOnly(why), false) => Err(why),
            _ => Ok(()),
        }
    }
}

/// Parse a parameter table into its struct (serde defaults for absent keys, unknown keys rejected).
pub fn parse<T: DeserializeOwned + Default>(table: Option<&toml::Value>) -> Result<T, String> {
    match table {
        None => Ok(T::default()),
        Some(v) => serde_path_to_error::deserialize(v.clone()).map_err(
            |e: serde_path_to_error::Error<toml::de::Error>| {
                let key = e.path().to_string();
                let message = e.into_inner().message().trim().to_string();
                if key == "." {
                    message
                } else {
                    format!("`{key}`: {message}")
                }
            },
        ),
    }
}

/// JSON of a parameter struct (for results and `list`).
pub fn to_json<T: serde::Serialize>(p: &T) -> serde_json::Value {
    serde_json::to_value(p).unwrap_or(serde_json::Value::Null)
}

/// Resolve a law's gains (required: the paper gives none).
pub fn law(
    r: &ResolveInput,
    law: Arc<dyn TimeScalingLaw>,
    combine: Option<Combine>,
) -> Result<Resolved, String> {
    let table = r
        .table
        .ok_or("missing: this law needs its gains `k_h` and `k_hdot` (the paper gives none)")?;
    let gains: LawGains = table
        .clone()
        .try_into()
        .map_err(|e: toml::de::Error| e.message().trim().to_string())?;
    gains.validate()?;
    Ok(Resolved {
        driver: Driver::Law {
            law,
            gains,
            combine,
        },
        params: to_json(&gains),
    })
}
