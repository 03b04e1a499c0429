//! The standard's Co-Simulation state model (FMI 2.0.4, section 4.2.4), written from the
//! standard, not from the adapter: the states, which functions each state allows, and which
//! variables may be set where.

use super::*;

/// The states of FMI 2.0 Co-Simulation (section 4.2.4).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum St {
    /// "start, end": no instance.
    StartEnd,
    Instantiated,
    InitializationMode,
    StepComplete,
    StepInProgress,
    StepFailed,
    StepCanceled,
    Terminated,
    Error,
    #[allow(dead_code)]
    Fatal,
}

/// Whether FMI 2.0 allows `f` in state `s`: the table of section 4.2.4 (Co-Simulation).
pub(crate) fn std_allows(f: &str, s: St) -> bool {
    use St::*;
    // The columns in which each row has an "x".
    const LIFECYCLE: &[St] = &[
        Instantiated,
        InitializationMode,
        StepComplete,
        StepFailed,
        StepCanceled,
        Terminated,
        Error,
    ];
    let ok: &[St] = match f {
        "fmi2Instantiate" => &[StartEnd],
        "fmi2SetDebugLogging" => &[
            Instantiated,
            InitializationMode,
            StepComplete,
            StepInProgress,
            StepFailed,
            StepCanceled,
            Terminated,
            Error,
        ],
        "fmi2FreeInstance"
        | "fmi2Reset"
        | "fmi2GetFMUstate"
        | "fmi2SetFMUstate"
        | "fmi2FreeFMUstate"
        | "fmi2SerializedFMUstateSize"
        | "fmi2SerializeFMUstate"
        | "fmi2DeSerializeFMUstate" => LIFECYCLE,
        "fmi2SetupExperiment" | "fmi2EnterInitializationMode" => &[Instantiated],
        "fmi2ExitInitializationMode" => &[InitializationMode],
        "fmi2Terminate" => &[StepComplete, StepFailed],
        "fmi2GetReal"
        | "fmi2GetInteger"
        | "fmi2GetBoolean"
        | "fmi2GetString"
        | "fmi2GetDirectionalDerivative" => &[
            InitializationMode,
            StepComplete,
            StepFailed,
            StepCanceled,
            Terminated,
            Error,
        ],
        "fmi2SetReal"
        | "fmi2SetInteger"
        | "fmi2SetBoolean"
        | "fmi2SetString"
        | "fmi2SetRealInputDerivatives" => &[Instantiated, InitializationMode, StepComplete],
        "fmi2GetRealOutputDerivatives" => {
            &[StepComplete, StepFailed, StepCanceled, Terminated, Error]
        }
        "fmi2DoStep" => &[StepComplete],
        "fmi2CancelStep" => &[StepInProgress],
        "fmi2GetStatus"
        | "fmi2GetRealStatus"
        | "fmi2GetIntegerStatus"
        | "fmi2GetBooleanStatus"
        | "fmi2GetStringStatus" => &[StepComplete, StepInProgress, StepFailed, Terminated],
        other => panic!("no such function in the table: {other}"),
    };
    ok.contains(&s)
}

/// Whether variable `v` may be set in state `s` (footnotes of the table: Instantiated: variability
/// != constant and initial = exact or approx; InitializationMode: variability != constant and
/// initial = exact, or causality = input; StepComplete: tunable parameters and inputs).
/// `None`: the standard leaves it open (inputs, which have no `initial`, in Instantiated).
pub(crate) fn std_settable(v: &VarInfo, s: St) -> Option<bool> {
    let constant = v.variability == Variability::Constant;
    let input = v.causality == Causality::Input;
    match s {
        St::Instantiated => {
            if input {
                return None;
            }
            Some(!constant && matches!(v.initial, Some(Initial::Exact) | Some(Initial::Approx)))
        }
        St::InitializationMode => Some(!constant && (v.initial == Some(Initial::Exact) || input)),
        St::StepComplete => Some(
            (v.causality == Causality::Parameter && v.variability == Variability::Tunable) || input,
        ),
        _ => Some(false),
    }
}
