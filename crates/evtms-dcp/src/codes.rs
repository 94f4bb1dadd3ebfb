//! The numbers of DCP 1.0: PDU types, states, error codes, operating modes, data types,
//! scopes, transport protocols, log levels and modes (DCP specification, section 3; the
//! same values as DCPLib's `constant/*.hpp`).

/// Defines a `u8`/`u16` code enum with its `from_*` conversion and its name.
macro_rules! codes {
    ($(#[$m:meta])* $name:ident : $t:ty { $($(#[$vm:meta])* $v:ident = $n:expr),* $(,)? }) => {
        $(#[$m])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
        #[allow(non_camel_case_types)]
        #[repr($t)]
        pub enum $name { $($(#[$vm])* $v = $n),* }
        impl $name {
            /// The code of a number, if it is one.
            pub fn from_code(x: $t) -> Option<Self> {
                match x { $($n => Some(Self::$v),)* _ => None }
            }
            /// The number.
            pub fn code(self) -> $t { self as $t }
            /// The name the specification gives it.
            pub fn name(self) -> &'static str {
                match self { $(Self::$v => stringify!($v)),* }
            }
        }
    };
}

codes! {
    /// PDU type identifier (`type_id`, the first byte of every PDU).
    PduType: u8 {
        /// register a slave
        STC_register = 0x01,
        /// deregister
        STC_deregister = 0x02,
        /// check the configuration
        STC_prepare = 0x03,
        /// apply the configuration (open ports)
        STC_configure = 0x04,
        /// initialise
        STC_initialize = 0x05,
        /// run (synchronise, then run)
        STC_run = 0x06,
        /// one computation (NRT)
        STC_do_step = 0x07,
        /// send the outputs
        STC_send_outputs = 0x08,
        /// stop
        STC_stop = 0x09,
        /// back to configuration
        STC_reset = 0x0A,
        /// time resolution
        CFG_time_res = 0x20,
        /// steps per data id
        CFG_steps = 0x21,
        /// an input of a data id
        CFG_input = 0x22,
        /// an output of a data id
        CFG_output = 0x23,
        /// clear the configuration
        CFG_clear = 0x24,
        /// where a data id is sent
        CFG_target_network_information = 0x25,
        /// where a data id is received
        CFG_source_network_information = 0x26,
        /// a parameter value
        CFG_parameter = 0x27,
        /// a tunable parameter of a parameter id
        CFG_tunable_parameter = 0x28,
        /// where a parameter id is received
        CFG_param_network_information = 0x29,
        /// logging of a category
        CFG_logging = 0x2A,
        /// scope of a data id
        CFG_scope = 0x2B,
        /// ask the state
        INF_state = 0x80,
        /// ask the error
        INF_error = 0x81,
        /// ask log entries
        INF_log = 0x82,
        /// acknowledgement
        RSP_ack = 0xB0,
        /// negative acknowledgement
        RSP_nack = 0xB1,
        /// the state
        RSP_state_ack = 0xB2,
        /// the error
        RSP_error_ack = 0xB3,
        /// log entries
        RSP_log_ack = 0xB4,
        /// the state changed
        NTF_state_changed = 0xE0,
        /// a log entry
        NTF_log = 0xE1,
        /// inputs and outputs
        DAT_input_output = 0xF0,
        /// tunable parameters
        DAT_parameter = 0xF1,
    }
}

codes! {
    /// Slave state (`state_id`).
    State: u8 {
        /// waiting for a master
        ALIVE = 0x00,
        /// registered, accepting configuration PDUs
        CONFIGURATION = 0x01,
        /// checking the configuration
        PREPARING = 0x02,
        /// configuration complete
        PREPARED = 0x03,
        /// applying the configuration
        CONFIGURING = 0x04,
        /// configured
        CONFIGURED = 0x05,
        /// initialising
        INITIALIZING = 0x06,
        /// initialised
        INITIALIZED = 0x07,
        /// sending the outputs of initialisation
        SENDING_I = 0x08,
        /// run started, synchronising
        SYNCHRONIZING = 0x09,
        /// synchronised
        SYNCHRONIZED = 0x0A,
        /// running
        RUNNING = 0x0B,
        /// computing a step (NRT)
        COMPUTING = 0x0C,
        /// step computed (NRT)
        COMPUTED = 0x0D,
        /// sending the outputs of a step (NRT)
        SENDING_D = 0x0E,
        /// stopping
        STOPPING = 0x0F,
        /// stopped
        STOPPED = 0x10,
        /// handling an error
        ERROR_HANDLING = 0x11,
        /// the error is handled
        ERROR_RESOLVED = 0x12,
    }
}

codes! {
    /// Error code of RSP_nack and RSP_error_ack.
    ErrorCode: u16 {
        /// no error
        NONE = 0x0000,
        /// generic protocol error
        PROTOCOL_ERROR_GENERIC = 0x1001,
        /// heartbeat missed
        PROTOCOL_ERROR_HEARTBEAT_MISSED = 0x1002,
        /// the PDU is not allowed in this state
        PROTOCOL_ERROR_PDU_NOT_ALLOWED_IN_THIS_STATE = 0x1003,
        /// a property was violated
        PROTOCOL_ERROR_PROPERTY_VIOLATED = 0x1004,
        /// a state transition is in progress
        PROTOCOL_ERROR_STATE_TRANSITION_IN_PROGRESS = 0x1005,
        /// wrong PDU length
        INVALID_LENGTH = 0x2001,
        /// unknown log category
        INVALID_LOG_CATEGORY = 0x2002,
        /// invalid log level
        INVALID_LOG_LEVEL = 0x2003,
        /// invalid log mode
        INVALID_LOG_MODE = 0x2004,
        /// unsupported major version
        INVALID_MAJOR_VERSION = 0x2005,
        /// unsupported minor version
        INVALID_MINOR_VERSION = 0x2006,
        /// invalid network information
        INVALID_NETWORK_INFORMATION = 0x2007,
        /// unsupported operating mode
        INVALID_OP_MODE = 0x2008,
        /// invalid payload
        INVALID_PAYLOAD = 0x2009,
        /// invalid scope
        INVALID_SCOPE = 0x200A,
        /// unsupported source data type
        INVALID_SOURCE_DATA_TYPE = 0x200B,
        /// invalid start time
        INVALID_START_TIME = 0x200C,
        /// the state id is not the slave's state
        INVALID_STATE_ID = 0x200D,
        /// invalid number of steps
        INVALID_STEPS = 0x200E,
        /// unsupported time resolution
        INVALID_TIME_RESOLUTION = 0x200F,
        /// invalid transport protocol
        INVALID_TRANSPORT_PROTOCOL = 0x2010,
        /// not this slave's UUID
        INVALID_UUID = 0x2011,
        /// no such value reference (or of the wrong causality)
        INVALID_VALUE_REFERENCE = 0x2012,
        /// unexpected sequence id
        INVALID_SEQUENCE_ID = 0x2013,
        /// a gap in the input positions
        INCOMPLETE_CONFIG_GAP_INPUT_POS = 0x3001,
        /// a gap in the output positions
        INCOMPLETE_CONFIG_GAP_OUTPUT_POS = 0x3002,
        /// a gap in the tunable parameter positions
        INCOMPLETE_CONFIG_GAP_TUNABLE_POS = 0x3003,
        /// an input data id without network information
        INCOMPLETE_CONFIG_NW_INFO_INPUT = 0x3004,
        /// an output data id without network information
        INCOMPLETE_CONFIG_NW_INFO_OUTPUT = 0x3005,
        /// a parameter id without network information
        INCOMPLETE_CONFIG_NW_INFO_TUNABLE = 0x3006,
        /// a data id without scope
        INCOMPLETE_CONFIG_SCOPE = 0x3007,
        /// an output data id without steps
        INCOMPLETE_CONFIG_STEPS = 0x3008,
        /// no time resolution
        INCOMPLETE_CONFIG_TIME_RESOLUTION = 0x3009,
        /// incomplete configuration
        INCOMPLETE_CONFIGURATION = 0x300A,
        /// logging on notification not supported
        NOT_SUPPORTED_LOG_ON_NOTIFICATION = 0x4001,
        /// logging on request not supported
        NOT_SUPPORTED_LOG_ON_REQUEST = 0x4002,
        /// variable steps not supported
        NOT_SUPPORTED_VARIABLE_STEPS = 0x4003,
        /// transport protocol not supported
        NOT_SUPPORTED_TRANSPORT_PROTOCOL = 0x4004,
        /// PDU not supported
        NOT_SUPPORTED_PDU = 0x4005,
        /// PDU size not supported
        NOT_SUPPORTED_PDU_SIZE = 0x4006,
    }
}

codes! {
    /// Operating mode.
    OpMode: u8 {
        /// hard real time
        HRT = 0,
        /// soft real time: the slave paces itself from the run's start time
        SRT = 1,
        /// non-real time: the master steps with STC_do_step
        NRT = 2,
    }
}

codes! {
    /// Data type of a value in a data PDU.
    DataType: u8 {
        /// u8
        uint8 = 0,
        /// u16
        uint16 = 1,
        /// u32
        uint32 = 2,
        /// u64
        uint64 = 3,
        /// i8
        int8 = 4,
        /// i16
        int16 = 5,
        /// i32
        int32 = 6,
        /// i64
        int64 = 7,
        /// f32
        float32 = 8,
        /// f64
        float64 = 9,
        /// a string (u32 length, bytes)
        string = 10,
        /// binary (u32 length, bytes)
        binary = 11,
    }
}

impl DataType {
    /// Bytes of a numeric value (`None`: string and binary, of variable length).
    pub fn size(self) -> Option<usize> {
        use DataType::*;
        match self {
            uint8 | int8 => Some(1),
            uint16 | int16 => Some(2),
            uint32 | int32 | float32 => Some(4),
            uint64 | int64 | float64 => Some(8),
            string | binary => None,
        }
    }

    /// A numeric value of this type read from `b` (its [`DataType::size`] bytes, little-endian)
    /// as f64.
    pub fn read_f64(self, b: &[u8]) -> Option<f64> {
        use DataType::*;
        let n = self.size()?;
        let b = b.get(..n)?;
        let mut a = [0u8; 8];
        a[..n].copy_from_slice(b);
        Some(match self {
            uint8 => a[0] as f64,
            int8 => a[0] as i8 as f64,
            uint16 => u16::from_le_bytes([a[0], a[1]]) as f64,
            int16 => i16::from_le_bytes([a[0], a[1]]) as f64,
            uint32 => u32::from_le_bytes([a[0], a[1], a[2], a[3]]) as f64,
            int32 => i32::from_le_bytes([a[0], a[1], a[2], a[3]]) as f64,
            float32 => f32::from_le_bytes([a[0], a[1], a[2], a[3]]) as f64,
            uint64 => u64::from_le_bytes(a) as f64,
            int64 => i64::from_le_bytes(a) as f64,
            float64 => f64::from_le_bytes(a),
            string | binary => return None,
        })
    }
}

codes! {
    /// Scope of a data id.
    Scope: u8 {
        /// initialisation, run and non-real time
        Initialization_Run_NonRealTime = 0,
        /// initialisation only
        Initialization = 1,
        /// run and non-real time only
        Run_NonRealTime = 2,
    }
}

impl Scope {
    /// Whether data of this scope is exchanged in initialisation.
    pub fn in_initialization(self) -> bool {
        self != Scope::Run_NonRealTime
    }
    /// Whether data of this scope is exchanged in the run.
    pub fn in_run(self) -> bool {
        self != Scope::Initialization
    }
}

codes! {
    /// Transport protocol of network information.
    Transport: u8 {
        /// UDP over IPv4 (the one this slave speaks)
        UDP_IPv4 = 0,
        /// Bluetooth RFCOMM
        rfcomm_Bluetooth = 1,
        /// CAN
        CAN_BASED = 2,
        /// USB
        USB = 3,
        /// TCP over IPv4
        TCP_IPv4 = 4,
    }
}

codes! {
    /// Log level.
    LogLevel: u8 {
        /// fatal
        FATAL = 0,
        /// error
        ERROR = 1,
        /// warning
        WARNING = 2,
        /// information
        INFORMATION = 3,
        /// debug
        DEBUG = 4,
    }
}

codes! {
    /// Log mode.
    LogMode: u8 {
        /// no logging
        NO_LOGGING = 0,
        /// entries kept until INF_log asks for them
        LOG_ON_REQUEST = 1,
        /// entries sent as NTF_log
        LOG_ON_NOTIFICATION = 2,
    }
}
