//! The channels the Foxglove view serves, with the recordings' topic names
//! and JSON schemas; a message is serialised only when a viewer wants it.

use std::sync::Arc;

use anyhow::{Context as _, Result};
use foxglove::{Context, PartialMetadata, RawChannel, Schema};
use usm_client::report::{event_json, event_schema, stats_json, stats_schema};
use usm_shm_schema::{DoctorReport, InstanceName, ModeEvent, StateSample, StatsSample};

pub const STATS_TOPIC: &str = "/usm/stats";
pub const DOCTOR_TOPIC: &str = "/usm/doctor";

/// The four channels, and a buffer each message is written into.
pub struct Channels {
    state: Arc<RawChannel>,
    events: Arc<RawChannel>,
    stats: Arc<RawChannel>,
    doctor: Arc<RawChannel>,
    json: Vec<u8>,
}

fn channel(
    context: &Arc<Context>,
    topic: &str,
    schema_name: &str,
    schema: Vec<u8>,
) -> Result<Arc<RawChannel>> {
    context
        .channel_builder(topic)
        .message_encoding("json")
        .schema(Schema::new(schema_name, "jsonschema", schema))
        .build_raw()
        .with_context(|| format!("cannot create the Foxglove channel {topic}"))
}

fn schema_bytes(schema: &serde_json::Value) -> Vec<u8> {
    serde_json::to_vec(schema).unwrap_or_default()
}

impl Channels {
    pub fn create(context: &Arc<Context>) -> Result<Channels> {
        Ok(Channels {
            state: channel(
                context,
                usm_recording::STATE_TOPIC,
                usm_recording::STATE_SCHEMA,
                usm_recording::json_schema::<StateSample>(),
            )?,
            events: channel(
                context,
                usm_recording::EVENTS_TOPIC,
                usm_shm_schema::event_json::EVENT_SCHEMA,
                schema_bytes(&event_schema()),
            )?,
            stats: channel(
                context,
                STATS_TOPIC,
                usm_client::report::STATS_SCHEMA,
                schema_bytes(&stats_schema()),
            )?,
            doctor: channel(
                context,
                DOCTOR_TOPIC,
                "usm.v6.DoctorReport",
                usm_recording::json_schema::<DoctorReport>(),
            )?,
            json: Vec::with_capacity(4096),
        })
    }

    pub fn state(&mut self, sample: &StateSample, log_time_ns: u64) {
        log(&self.state, &mut self.json, sample, log_time_ns);
    }

    pub fn event(&mut self, event: &ModeEvent, log_time_ns: u64) {
        log(
            &self.events,
            &mut self.json,
            &event_json(event),
            log_time_ns,
        );
    }

    pub fn stats(&mut self, instance: &InstanceName, stats: &StatsSample, log_time_ns: u64) {
        let value = stats_json(instance.as_str(), stats, None);
        log(&self.stats, &mut self.json, &value, log_time_ns);
    }

    pub fn doctor(&mut self, report: &DoctorReport, log_time_ns: u64) {
        log(&self.doctor, &mut self.json, report, log_time_ns);
    }
}

fn log<T: serde::Serialize>(
    channel: &RawChannel,
    json: &mut Vec<u8>,
    message: &T,
    log_time_ns: u64,
) {
    if !channel.has_sinks() {
        return;
    }
    json.clear();
    // A plain struct or value into a Vec cannot fail to serialise.
    if serde_json::to_writer(&mut *json, message).is_ok() {
        channel.log_with_meta(json, PartialMetadata::with_log_time(log_time_ns));
    }
}
