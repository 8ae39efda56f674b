//! Typed ports: a [`Sender`] publishes and wakes, a [`Receiver`] drains and sleeps with a
//! bound.
//!
//! iceoryx2's publish-subscribe has no wake-up of its own, so each topic is a pub/sub service
//! plus an event service of the same name. Sending copies the message into a loaned
//! shared-memory sample, stamps its header, publishes it and notifies; none of that allocates.

use core::fmt;
use core::time::Duration;
use std::time::Instant;

use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use iceoryx2::service::builder::event::{EventOpenError, EventOpenOrCreateError};
use iceoryx2::service::builder::publish_subscribe::{
    PublishSubscribeOpenError, PublishSubscribeOpenOrCreateError,
};
use iceoryx2::service::port_factory::{event as event_factory, publish_subscribe as ps_factory};
use shared_types::Message;

use crate::clock::monotonic_ns;
use crate::topics::Topic;

/// Name, size and alignment of a payload type, as iceoryx2 records it for a service.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TypeInfo {
    /// The stable type name, e.g. `disasm/RobotState/v2`.
    pub name: String,
    /// `size_of`, bytes.
    pub size: usize,
    /// `align_of`, bytes.
    pub alignment: usize,
}

impl TypeInfo {
    /// The type information of `T` as this binary sees it.
    pub fn of<T: ZeroCopySend>() -> Self {
        // SAFETY: `type_name` is only marked unsafe because implementors must keep names
        // unique; reading it has no preconditions.
        let name = unsafe { <T as ZeroCopySend>::type_name() };
        Self {
            name: name.to_owned(),
            size: size_of::<T>(),
            alignment: align_of::<T>(),
        }
    }
}

impl fmt::Display for TypeInfo {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} ({} bytes, align {})",
            self.name, self.size, self.alignment
        )
    }
}

/// Opening a topic failed.
#[derive(Debug, thiserror::Error)]
pub enum OpenError {
    /// The service exists with a different payload type, size or alignment: another binary
    /// version, or a wrong topic. Nothing was received.
    #[error("service '{service}' carries {theirs}, but this process expects {ours}")]
    TypeMismatch {
        /// Full service name.
        service: String,
        /// What this process was built with.
        ours: TypeInfo,
        /// What the existing service was created with (`unknown` if it could not be read).
        theirs: TypeInfo,
    },
    /// The service name is not valid for iceoryx2.
    #[error("'{service}' is not a valid service name: {reason}")]
    InvalidName {
        /// The name that was refused.
        service: String,
        /// iceoryx2's reason.
        reason: String,
    },
    /// The service could not be opened or created (permissions, limits, corrupt state).
    #[error("cannot open service '{service}': {reason}")]
    Service {
        /// Full service name.
        service: String,
        /// iceoryx2's reason.
        reason: String,
    },
    /// The service opened but a port on it could not be created (for example the service
    /// already has its maximum number of publishers).
    #[error("cannot create a {port} on service '{service}': {reason}")]
    Port {
        /// Full service name.
        service: String,
        /// Which port: publisher, subscriber, notifier or listener.
        port: &'static str,
        /// iceoryx2's reason.
        reason: String,
    },
}

/// Sending a message failed.
#[derive(Debug, thiserror::Error)]
pub enum SendError {
    /// No shared-memory sample could be loaned (all are in use by slow subscribers).
    #[error("cannot loan a sample on '{service}': {reason}")]
    Loan {
        /// Full service name.
        service: String,
        /// iceoryx2's reason.
        reason: String,
    },
    /// Publishing or notifying failed.
    #[error("cannot deliver on '{service}': {reason}")]
    Deliver {
        /// Full service name.
        service: String,
        /// iceoryx2's reason.
        reason: String,
    },
}

/// Connecting a receiver to its publisher failed.
#[derive(Debug, thiserror::Error)]
pub enum ConnectError {
    /// Nobody published on the topic within the start-up bound.
    #[error("no publisher on '{service}' after {waited_ms} ms")]
    NoPublisher {
        /// Full service name.
        service: String,
        /// How long we waited.
        waited_ms: u64,
    },
    /// A stop was requested while waiting.
    #[error("stop requested while waiting for a publisher on '{service}'")]
    Stopped {
        /// Full service name.
        service: String,
    },
    /// iceoryx2 could not establish the connection.
    #[error("cannot connect to the publishers of '{service}': {reason}")]
    Connection {
        /// Full service name.
        service: String,
        /// iceoryx2's reason.
        reason: String,
    },
}

/// Receiving failed (the connection to a publisher is corrupt).
#[derive(Debug, thiserror::Error)]
#[error("cannot receive on '{service}': {reason}")]
pub struct RecvError {
    /// Full service name.
    pub service: String,
    /// iceoryx2's reason.
    pub reason: String,
}

fn service_name(service: &str) -> Result<ServiceName, OpenError> {
    ServiceName::new(service).map_err(|e| OpenError::InvalidName {
        service: service.to_owned(),
        reason: format!("{e:?}"),
    })
}

/// How long opening a service waits for another process that is still creating it. iceoryx2
/// gives up after its own creation timeout; on a loaded machine the creator can be preempted
/// for longer, and the processes of a set open the same services at the same moment.
const CREATION_WAIT: Duration = Duration::from_secs(5);

/// Calls `open` again while it fails because another process is still creating the service
/// (`in_creation`), for at most [`CREATION_WAIT`].
fn while_in_creation<R, E>(
    mut open: impl FnMut() -> Result<R, E>,
    in_creation: impl Fn(&E) -> bool,
) -> Result<R, E> {
    let start = Instant::now();
    loop {
        match open() {
            Err(e) if in_creation(&e) && start.elapsed() < CREATION_WAIT => {
                std::thread::sleep(Duration::from_millis(10));
            }
            result => return result,
        }
    }
}

/// Opens (or creates) the pub/sub half of `topic`, turning a type clash into
/// [`OpenError::TypeMismatch`] with both types spelled out.
fn open_pubsub<T: Message>(
    node: &Node<ipc::Service>,
    service: &str,
    topic: &Topic<T>,
) -> Result<ps_factory::PortFactory<ipc::Service, T, ()>, OpenError> {
    let name = service_name(service)?;
    let result = while_in_creation(
        || {
            node.service_builder(&name)
                .publish_subscribe::<T>()
                .subscriber_max_buffer_size(topic.buffer)
                .history_size(topic.history)
                .max_publishers(topic.max_publishers)
                .max_subscribers(topic.max_subscribers)
                .open_or_create()
        },
        |e| {
            matches!(
                e,
                PublishSubscribeOpenOrCreateError::PublishSubscribeOpenError(
                    PublishSubscribeOpenError::HangsInCreation
                ) | PublishSubscribeOpenOrCreateError::SystemInFlux
            )
        },
    );
    match result {
        Ok(factory) => Ok(factory),
        Err(PublishSubscribeOpenOrCreateError::PublishSubscribeOpenError(
            PublishSubscribeOpenError::IncompatibleTypes,
        )) => Err(OpenError::TypeMismatch {
            service: service.to_owned(),
            ours: TypeInfo::of::<T>(),
            theirs: existing_payload_type(&name, node.config()),
        }),
        Err(e) => Err(OpenError::Service {
            service: service.to_owned(),
            reason: format!("{e:?}"),
        }),
    }
}

/// The payload type an existing pub/sub service was created with.
fn existing_payload_type(name: &ServiceName, config: &Config) -> TypeInfo {
    let unknown = || TypeInfo {
        name: "an unknown type".into(),
        size: 0,
        alignment: 0,
    };
    match ipc::Service::details(name, config, MessagingPattern::PublishSubscribe) {
        Ok(Some(details)) => {
            let payload = details
                .static_details
                .publish_subscribe()
                .message_type_details()
                .payload;
            TypeInfo {
                name: payload.type_name().to_string(),
                size: payload.size(),
                alignment: payload.alignment(),
            }
        }
        _ => unknown(),
    }
}

fn open_event(
    node: &Node<ipc::Service>,
    service: &str,
) -> Result<event_factory::PortFactory<ipc::Service>, OpenError> {
    let name = service_name(service)?;
    while_in_creation(
        || node.service_builder(&name).event().open_or_create(),
        |e| {
            matches!(
                e,
                EventOpenOrCreateError::EventOpenError(EventOpenError::HangsInCreation)
                    | EventOpenOrCreateError::SystemInFlux
            )
        },
    )
    .map_err(|e| OpenError::Service {
        service: service.to_owned(),
        reason: format!("{e:?}"),
    })
}

fn port_error(service: &str, port: &'static str, e: impl fmt::Debug) -> OpenError {
    OpenError::Port {
        service: service.to_owned(),
        port,
        reason: format!("{e:?}"),
    }
}

/// Publishes messages of one topic and wakes its receivers.
pub struct Sender<T: Message> {
    service: String,
    pubsub: ps_factory::PortFactory<ipc::Service, T, ()>,
    event: event_factory::PortFactory<ipc::Service>,
    publisher: Publisher<ipc::Service, T, ()>,
    notifier: Notifier<ipc::Service>,
    seq: u64,
}

impl<T: Message> Sender<T> {
    pub(crate) fn open(
        node: &Node<ipc::Service>,
        service: String,
        topic: &Topic<T>,
    ) -> Result<Self, OpenError> {
        let pubsub = open_pubsub(node, &service, topic)?;
        let event = open_event(node, &service)?;
        let publisher = pubsub
            .publisher_builder()
            .create()
            .map_err(|e| port_error(&service, "publisher", e))?;
        let notifier = event
            .notifier_builder()
            .create()
            .map_err(|e| port_error(&service, "notifier", e))?;
        Ok(Self {
            service,
            pubsub,
            event,
            publisher,
            notifier,
            seq: 0,
        })
    }

    /// Stamps `msg`'s header (sequence number and publish time; the tick is the caller's),
    /// publishes a copy and wakes every receiver. Allocation-free.
    pub fn send(&mut self, msg: &T) -> Result<(), SendError> {
        let sample = self.publisher.loan_uninit().map_err(|e| SendError::Loan {
            service: self.service.clone(),
            reason: format!("{e:?}"),
        })?;
        let mut copy = *msg;
        let header = copy.header_mut();
        header.seq = self.seq;
        header.stamp_ns = monotonic_ns();
        let sample = sample.write_payload(copy);
        sample.send().map_err(|e| SendError::Deliver {
            service: self.service.clone(),
            reason: format!("{e:?}"),
        })?;
        self.notifier.notify().map_err(|e| SendError::Deliver {
            service: self.service.clone(),
            reason: format!("{e:?}"),
        })?;
        self.seq += 1;
        Ok(())
    }

    /// Full service name.
    pub fn service(&self) -> &str {
        &self.service
    }

    /// Subscribers currently connected to the topic (including any of this process).
    pub fn subscriber_count(&self) -> usize {
        self.pubsub.dynamic_config().number_of_subscribers()
    }

    /// Listeners on the topic's wake-up event.
    pub fn listener_count(&self) -> usize {
        self.event.dynamic_config().number_of_listeners()
    }
}

/// Receives messages of one topic, sleeping on its wake-up event between them.
pub struct Receiver<T: Message> {
    service: String,
    pubsub: ps_factory::PortFactory<ipc::Service, T, ()>,
    subscriber: Subscriber<ipc::Service, T, ()>,
    listener: Listener<ipc::Service>,
}

impl<T: Message> Receiver<T> {
    pub(crate) fn open(
        node: &Node<ipc::Service>,
        service: String,
        topic: &Topic<T>,
    ) -> Result<Self, OpenError> {
        let pubsub = open_pubsub(node, &service, topic)?;
        let event = open_event(node, &service)?;
        let subscriber = pubsub
            .subscriber_builder()
            .buffer_size(topic.buffer)
            .create()
            .map_err(|e| port_error(&service, "subscriber", e))?;
        let listener = event
            .listener_builder()
            .create()
            .map_err(|e| port_error(&service, "listener", e))?;
        Ok(Self {
            service,
            pubsub,
            subscriber,
            listener,
        })
    }

    /// The oldest unread message, if any. Never blocks.
    pub fn try_recv(&self) -> Result<Option<T>, RecvError> {
        match self.subscriber.receive() {
            Ok(Some(sample)) => Ok(Some(*sample.payload())),
            Ok(None) => Ok(None),
            Err(e) => Err(RecvError {
                service: self.service.clone(),
                reason: format!("{e:?}"),
            }),
        }
    }

    /// Calls `f` on the oldest unread message in place (no copy of large frames).
    pub fn try_recv_with<R>(&self, f: impl FnOnce(&T) -> R) -> Result<Option<R>, RecvError> {
        match self.subscriber.receive() {
            Ok(Some(sample)) => Ok(Some(f(sample.payload()))),
            Ok(None) => Ok(None),
            Err(e) => Err(RecvError {
                service: self.service.clone(),
                reason: format!("{e:?}"),
            }),
        }
    }

    /// Waits until a message arrives or `timeout` passes. `Ok(None)` means the time ran out.
    pub fn recv_timeout(&self, timeout: Duration) -> Result<Option<T>, RecvError> {
        let deadline = Instant::now() + timeout;
        loop {
            if let Some(msg) = self.try_recv()? {
                return Ok(Some(msg));
            }
            if !self.wait_for_wakeup(deadline)? {
                return self.try_recv();
            }
        }
    }

    /// Like [`Receiver::recv_timeout`], but calls `f` on the message in place.
    pub fn recv_timeout_with<R>(
        &self,
        timeout: Duration,
        mut f: impl FnMut(&T) -> R,
    ) -> Result<Option<R>, RecvError> {
        let deadline = Instant::now() + timeout;
        loop {
            if let Some(r) = self.try_recv_with(&mut f)? {
                return Ok(Some(r));
            }
            if !self.wait_for_wakeup(deadline)? {
                return self.try_recv_with(&mut f);
            }
        }
    }

    /// Sleeps on the wake-up event until notified or `deadline`; `Ok(false)` once the
    /// deadline has passed. Drains all pending notifications (they coalesce anyway).
    pub fn wait_for_wakeup(&self, deadline: Instant) -> Result<bool, RecvError> {
        let now = Instant::now();
        if now >= deadline {
            return Ok(false);
        }
        match self.listener.timed_wait(|_| {}, deadline - now) {
            Ok(_) => Ok(true),
            // A signal that is not a stop (SIGCONT after SIGSTOP, a profiler's) interrupts the
            // wait like a spurious wake-up: the caller looks again and waits on.
            Err(iceoryx2::port::listener::ListenerWaitError::InterruptSignal)
                if !crate::shutdown::stop_signalled() =>
            {
                Ok(true)
            }
            Err(e) => Err(RecvError {
                service: self.service.clone(),
                reason: format!("{e:?}"),
            }),
        }
    }

    /// Waits (bounded) until the topic has a publisher, then connects to it.
    ///
    /// iceoryx2 connects a subscriber to new publishers lazily, when it next receives; a
    /// sample published before that is not seen. A follower therefore connects its inputs
    /// first and only then opens the outputs its peer waits for, so that when the peer sees
    /// them, everything it publishes from then on arrives.
    pub fn connect(
        &self,
        timeout: Duration,
        stop: &crate::ShutdownFlag,
    ) -> Result<(), ConnectError> {
        let start = Instant::now();
        while self.publisher_count() == 0 {
            if stop.is_requested() {
                return Err(ConnectError::Stopped {
                    service: self.service.clone(),
                });
            }
            if start.elapsed() >= timeout {
                return Err(ConnectError::NoPublisher {
                    service: self.service.clone(),
                    waited_ms: timeout.as_millis() as u64,
                });
            }
            std::thread::sleep(Duration::from_millis(1));
        }
        self.subscriber
            .has_samples()
            .map(|_| ())
            .map_err(|e| ConnectError::Connection {
                service: self.service.clone(),
                reason: format!("{e:?}"),
            })
    }

    /// Full service name.
    pub fn service(&self) -> &str {
        &self.service
    }

    /// Publishers currently connected to the topic.
    pub fn publisher_count(&self) -> usize {
        self.pubsub.dynamic_config().number_of_publishers()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn opening_waits_while_another_process_creates_the_service_and_no_longer() {
        let mut calls = 0;
        let r: Result<u32, &str> = while_in_creation(
            || {
                calls += 1;
                if calls < 3 {
                    Err("in creation")
                } else {
                    Ok(calls)
                }
            },
            |e| *e == "in creation",
        );
        assert_eq!(r, Ok(3));
        // Any other failure is returned at once.
        let mut calls = 0;
        let r: Result<u32, &str> = while_in_creation(
            || {
                calls += 1;
                Err("incompatible")
            },
            |e| *e == "in creation",
        );
        assert_eq!((r, calls), (Err("incompatible"), 1));
    }
}
