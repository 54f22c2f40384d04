//! A badly behaved client for the end-to-end tests, doing what `usmctl`
//! never does: `half-request` sends a setpoint and never takes the reply;
//! `stalled-subscriber` subscribes to the state and never reads it. Each
//! says so on stderr, then sleeps until killed.

use std::time::Duration;

use iceoryx2::prelude::*;
use usm_shm_schema::{
    CommandKind, CommandReply, CommandRequest, InstanceName, ServiceNames, StateSample,
};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let (Some(mode), Some(instance)) = (args.get(1), args.get(2)) else {
        fail("usage: usm-misbehave half-request|stalled-subscriber INSTANCE");
    };
    let instance = InstanceName::new(instance).unwrap_or_else(|e| fail(&e.to_string()));
    // Held like every client's: killed with it, its lock goes too.
    let _instance_dir = usm_shm_schema::instance_dir::InstanceDir::open(&instance)
        .unwrap_or_else(|e| fail(&e.to_string()));
    let node = usm_shm_schema::channel::create_node(&instance, "usm-misbehave")
        .unwrap_or_else(|e| fail(&format!("node: {e:?}")));
    let services = instance.services();
    match mode.as_str() {
        "half-request" => {
            let name = service(&services.command);
            let service = node
                .service_builder(&name)
                .request_response::<CommandRequest, CommandReply>()
                .open()
                .unwrap_or_else(|e| fail(&format!("command service: {e:?}")));
            let client = service
                .client_builder()
                .create()
                .unwrap_or_else(|e| fail(&format!("client: {e:?}")));
            let request = CommandRequest::new(
                CommandKind::SetpointAbsolute,
                500.0,
                usm_shm_schema::PositionUnit::Counts,
            );
            let _pending = client
                .send_copy(request)
                .unwrap_or_else(|e| fail(&format!("send: {e:?}")));
            eprintln!("sent");
            sleep_until_killed();
        }
        "stalled-subscriber" => {
            let name = service(&services.state);
            let service = node
                .service_builder(&name)
                .publish_subscribe::<StateSample>()
                .open()
                .unwrap_or_else(|e| fail(&format!("state service: {e:?}")));
            let _subscriber = service
                .subscriber_builder()
                .create()
                .unwrap_or_else(|e| fail(&format!("subscriber: {e:?}")));
            eprintln!("subscribed");
            sleep_until_killed();
        }
        other => fail(&format!("unknown mode '{other}'")),
    }
}

fn service(name: &str) -> ServiceName {
    ServiceNames::service_name(name).unwrap_or_else(|| fail(&format!("bad service name {name}")))
}

fn sleep_until_killed() -> ! {
    loop {
        std::thread::sleep(Duration::from_secs(60));
    }
}

fn fail(message: &str) -> ! {
    eprintln!("usm-misbehave: {message}");
    std::process::exit(2);
}
