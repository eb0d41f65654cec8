//! Test doubles for the cell traits: a robot that records what it was told and a sensor that plays
//! back a script.

use crate::cell::{CellError, ForceSensor, Robot};
use crate::motion::PoseIncrement;
use crate::wrench::Wrench;
use std::collections::VecDeque;

/// A robot that records every increment and never fails.
#[derive(Debug, Default, Clone)]
pub struct RecordingRobot {
    /// Every increment commanded, in order.
    pub moves: Vec<PoseIncrement>,
}

impl Robot for RecordingRobot {
    fn move_relative(&mut self, increment: &PoseIncrement) -> Result<(), CellError> {
        self.moves.push(*increment);
        Ok(())
    }
}

/// A sensor that returns a scripted sequence of wrenches, validating each like a real driver
/// (non-finite components are an error); after the script ends it repeats the last reading.
#[derive(Debug, Clone)]
pub struct ScriptedSensor {
    script: VecDeque<Wrench>,
    last: Wrench,
}

impl ScriptedSensor {
    /// A sensor that will return `script` in order.
    pub fn new(script: Vec<Wrench>) -> Self {
        ScriptedSensor { script: script.into(), last: Wrench::ZERO }
    }
}

impl ForceSensor for ScriptedSensor {
    fn read_wrench(&mut self) -> Result<Wrench, CellError> {
        if let Some(w) = self.script.pop_front() {
            self.last = w;
        }
        if let Some((component, value)) = self.last.first_non_finite() {
            return Err(CellError::InvalidReading { component, value });
        }
        Ok(self.last)
    }
}
