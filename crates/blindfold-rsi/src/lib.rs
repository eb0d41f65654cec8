//! KUKA RobotSensorInterface (XML over UDP) streaming: frames, connection, real-time streamer implementing the Robot trait.
//!
//! (Under construction: this crate is being written.)
#![deny(missing_docs)]
