//! What the master configured (CFG_* PDUs), and the plan checked from it at STC_prepare: the
//! data ids with their inputs and outputs in payload order, their network information, steps
//! and scopes, the time resolution, parameters and logging.

use crate::codes::{DataType, ErrorCode, LogLevel, LogMode, Scope};
use std::collections::BTreeMap;
use std::net::SocketAddrV4;

/// The configuration as received.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Config {
    /// time resolution: numerator, denominator \[s\]
    pub time_res: Option<(u32, u32)>,
    /// steps per output data id
    pub steps: BTreeMap<u16, u32>,
    /// inputs per data id: position → (value reference, the master's data type)
    pub inputs: BTreeMap<u16, BTreeMap<u16, (u64, DataType)>>,
    /// outputs per data id: position → value reference
    pub outputs: BTreeMap<u16, BTreeMap<u16, u64>>,
    /// where input data ids are received
    pub source: BTreeMap<u16, SocketAddrV4>,
    /// where output data ids are sent
    pub target: BTreeMap<u16, SocketAddrV4>,
    /// parameter values set before the run (value reference, value)
    pub parameters: Vec<(u64, f64)>,
    /// tunable parameters per parameter id: position → (value reference, data type)
    pub tunables: BTreeMap<u16, BTreeMap<u16, (u64, DataType)>>,
    /// where parameter ids are received
    pub param_source: BTreeMap<u16, SocketAddrV4>,
    /// scope per data id
    pub scope: BTreeMap<u16, Scope>,
    /// logging per category
    pub logging: BTreeMap<u8, (LogLevel, LogMode)>,
}

/// The time resolution when the master sends none \[s\]: 1 ms (the description's recommended).
pub const DEFAULT_TIME_RES: (u32, u32) = (1, 1000);
/// Finest and coarsest time resolution accepted \[s\].
pub const TIME_RES_RANGE_S: (f64, f64) = (1e-4, 1.0);

/// One input of a data id in payload order.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InSlot {
    /// value reference
    pub vr: u64,
    /// the master's data type
    pub dtype: DataType,
    /// offset in the payload \[bytes\]
    pub offset: usize,
}

/// The inputs of a data id (DAT_input_output or DAT_parameter to the slave).
#[derive(Debug, Clone, PartialEq)]
pub struct InPdu {
    /// data id (parameter id)
    pub id: u16,
    /// in payload order
    pub slots: Vec<InSlot>,
    /// the payload's length \[bytes\]
    pub len: usize,
    /// where it is received
    pub source: SocketAddrV4,
    /// scope
    pub scope: Scope,
}

/// The outputs of a data id (DAT_input_output from the slave).
#[derive(Debug, Clone, PartialEq)]
pub struct OutPdu {
    /// data id
    pub id: u16,
    /// value references in payload order (each sent as float64)
    pub vrs: Vec<u64>,
    /// sent every this many time-resolution steps
    pub steps: u32,
    /// where it is sent
    pub target: SocketAddrV4,
    /// scope
    pub scope: Scope,
}

/// The checked configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// time resolution \[s\]
    pub res_s: f64,
    /// input data ids
    pub inputs: Vec<InPdu>,
    /// output data ids
    pub outputs: Vec<OutPdu>,
    /// tunable parameter ids
    pub tunables: Vec<InPdu>,
    /// parameter values set before the run
    pub parameters: Vec<(u64, f64)>,
}

fn in_pdus(
    map: &BTreeMap<u16, BTreeMap<u16, (u64, DataType)>>,
    net: &BTreeMap<u16, SocketAddrV4>,
    scope: &BTreeMap<u16, Scope>,
    gap: ErrorCode,
    no_net: ErrorCode,
) -> Result<Vec<InPdu>, ErrorCode> {
    let mut v = Vec::new();
    for (&id, slots) in map {
        let mut offset = 0;
        let mut list = Vec::new();
        for (k, (&pos, &(vr, dtype))) in slots.iter().enumerate() {
            if pos as usize != k {
                return Err(gap);
            }
            list.push(InSlot { vr, dtype, offset });
            // numeric types only (checked at CFG_input)
            offset += dtype.size().unwrap_or(0);
        }
        let source = *net.get(&id).ok_or(no_net)?;
        v.push(InPdu {
            id,
            slots: list,
            len: offset,
            source,
            scope: scope.get(&id).copied().unwrap_or(Scope::Initialization_Run_NonRealTime),
        });
    }
    Ok(v)
}

impl Config {
    /// Checks the configuration at STC_prepare: positions without gaps, network information
    /// for every data id and parameter id; the error code names what is missing.
    pub fn plan(&self) -> Result<Plan, ErrorCode> {
        let (num, den) = self.time_res.unwrap_or(DEFAULT_TIME_RES);
        let res_s = num as f64 / den as f64;
        let inputs = in_pdus(
            &self.inputs,
            &self.source,
            &self.scope,
            ErrorCode::INCOMPLETE_CONFIG_GAP_INPUT_POS,
            ErrorCode::INCOMPLETE_CONFIG_NW_INFO_INPUT,
        )?;
        let tunables = in_pdus(
            &self.tunables,
            &self.param_source,
            &BTreeMap::new(),
            ErrorCode::INCOMPLETE_CONFIG_GAP_TUNABLE_POS,
            ErrorCode::INCOMPLETE_CONFIG_NW_INFO_TUNABLE,
        )?;
        let mut outputs = Vec::new();
        for (&id, slots) in &self.outputs {
            let mut vrs = Vec::new();
            for (k, (&pos, &vr)) in slots.iter().enumerate() {
                if pos as usize != k {
                    return Err(ErrorCode::INCOMPLETE_CONFIG_GAP_OUTPUT_POS);
                }
                vrs.push(vr);
            }
            let target = *self.target.get(&id).ok_or(ErrorCode::INCOMPLETE_CONFIG_NW_INFO_OUTPUT)?;
            outputs.push(OutPdu {
                id,
                vrs,
                steps: self.steps.get(&id).copied().unwrap_or(1),
                target,
                scope: self.scope.get(&id).copied().unwrap_or(Scope::Initialization_Run_NonRealTime),
            });
        }
        Ok(Plan { res_s, inputs, outputs, tunables, parameters: self.parameters.clone() })
    }
}
