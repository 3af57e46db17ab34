//! An observer's costly work done on a thread of its own while the run steps on: the strips of
//! a sample ([`super::Sampler`]) and a trajectory frame ([`super::Trajectory`], written into
//! the file the thread holds meanwhile), each from a copy of what it reads, taken at the step.
//! One piece of work is in flight at a time and is completed (its result written where it would
//! have been written on the run's thread, the file taken back) before the next is sent, at a
//! checkpoint and at the end, so that every file has the bits and the order it has without the
//! thread.

use std::sync::mpsc::{Receiver, Sender, channel};
use std::thread::JoinHandle;

/// Whether work apart can gain: the process may use more than one CPU (on one, a copy and a
/// hand-off on the same core cost without a gain).
fn worth_a_thread() -> bool {
    std::thread::available_parallelism().map_or(1, |n| n.get()) > 1
}

/// A thread that turns each input it is sent into an output; the input comes back with its
/// output, so that its buffers can be used again.
pub(super) struct Apart<I, O> {
    to: Option<Sender<I>>,
    from: Receiver<(I, O)>,
    handle: Option<JoinHandle<()>>,
}

impl<I: Send + 'static, O: Send + 'static> Apart<I, O> {
    /// [`start`](Self::start) when `apart` says so (None: when the process may use more than
    /// one CPU); None where the work stays on the caller's thread.
    pub(super) fn start_if(
        apart: Option<bool>,
        name: &str,
        work: impl Fn(&mut I) -> O + Send + 'static,
    ) -> Option<Apart<I, O>> {
        if apart.unwrap_or_else(worth_a_thread) {
            Apart::start(name, work)
        } else {
            None
        }
    }

    /// The thread `name` doing `work`, or None when the system refuses a thread.
    pub(super) fn start(
        name: &str,
        work: impl Fn(&mut I) -> O + Send + 'static,
    ) -> Option<Apart<I, O>> {
        let (to, jobs) = channel::<I>();
        let (done, from) = channel();
        let run = move || {
            for mut input in jobs {
                let output = work(&mut input);
                if done.send((input, output)).is_err() {
                    break;
                }
            }
        };
        let handle = std::thread::Builder::new()
            .name(name.into())
            .spawn(run)
            .ok()?;
        Some(Apart {
            to: Some(to),
            from,
            handle: Some(handle),
        })
    }

    /// Send `input` to the thread (the caller receives its output before it sends another).
    pub(super) fn send(&mut self, input: I) {
        let to = self.to.as_ref().expect("open until dropped");
        // A send fails only when the thread has ended, by a panic, which `receive` passes on.
        let _ = to.send(input);
    }

    /// The input last sent and its output; a panic of the thread is passed on.
    pub(super) fn receive(&mut self) -> (I, O) {
        match self.from.recv() {
            Ok(done) => done,
            Err(_) => match self.handle.take().map(JoinHandle::join) {
                Some(Err(panic)) => std::panic::resume_unwind(panic),
                _ => unreachable!("the thread ends only when dropped, or by a panic"),
            },
        }
    }
}

impl<I, O> Drop for Apart<I, O> {
    fn drop(&mut self) {
        self.to.take();
        if let Some(h) = self.handle.take() {
            let _ = h.join();
        }
    }
}

/// For the observers' tests: the observer `make(path, apart)` makes, writing `path`, in a run of
/// `steps` steps of a prepared 30 x 30 box observed every `every` steps and after the last, once
/// with its work apart and once on the run's thread: the file it wrote and the run's report,
/// for each.
#[cfg(test)]
pub(super) fn both_ways(
    steps: u64,
    every: u64,
    make: impl Fn(&std::path::Path, bool) -> Box<dyn super::Observer>,
) -> Vec<(Vec<u8>, super::Report)> {
    use crate::recipe::{self, Stage};
    let set = ["system.box=[30.0,30.0]".to_string()];
    let cfg = crate::config::Config::load(None, &set).unwrap();
    let start = recipe::prepare(&cfg).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let runs = [true, false].map(|apart| {
        let path = dir.path().join(format!("apart_{apart}"));
        let stage = Stage::new(0.8, true, steps);
        let mut sim = recipe::simulation(&cfg, start.clone(), stage).unwrap();
        sim.observe(super::Trigger::EveryAndLast(every), make(&path, apart));
        sim.run(steps).unwrap();
        let report = sim.finish().unwrap();
        (std::fs::read(&path).unwrap(), report)
    });
    runs.into()
}

#[cfg(test)]
mod tests {
    use super::Apart;

    #[test]
    fn each_input_comes_back_with_its_output_and_a_panic_reaches_the_caller() {
        let mut a = Apart::start("test", |x: &mut Vec<u64>| {
            assert!(x.len() < 3, "too long");
            x.iter().sum::<u64>()
        })
        .unwrap();
        a.send(vec![1, 2]);
        let (back, sum) = a.receive();
        assert_eq!((back, sum), (vec![1, 2], 3));
        a.send(vec![1, 2, 3]);
        let caught = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| a.receive()));
        let message = caught.unwrap_err();
        assert_eq!(message.downcast_ref::<&str>(), Some(&"too long"));
    }
}
