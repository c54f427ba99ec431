//! The process-wide wasmtime engine and its epoch ticker.

use crate::{WasmError, WasmLimits};
use std::sync::OnceLock;
use std::time::Duration;
use wasmtime::{Config, Engine, InstanceAllocationStrategy, PoolingAllocationConfig};

/// Period of the epoch ticker, ms: deadlines are whole ticks.
pub(crate) const TICK_MS: u64 = 1;

/// Component instances the pooling allocator holds at once (each loaded plugin holds one).
const POOL_INSTANCES: u32 = 100;

static ENGINE: OnceLock<Result<Engine, String>> = OnceLock::new();

/// The engine every component runs on, created (with its ticker thread) on first use.
pub(crate) fn shared() -> Result<&'static Engine, WasmError> {
    ENGINE
        .get_or_init(create)
        .as_ref()
        .map_err(|e| WasmError::Engine(e.clone()))
}

fn config() -> Config {
    let mut pool = PoolingAllocationConfig::default();
    pool.total_component_instances(POOL_INSTANCES)
        .total_core_instances(2 * POOL_INSTANCES)
        .total_memories(POOL_INSTANCES)
        .total_tables(2 * POOL_INSTANCES)
        .max_memory_size(WasmLimits::MAX_MEMORY_BYTES);
    let mut config = Config::new();
    config
        .wasm_component_model(true)
        .epoch_interruption(true)
        .consume_fuel(true)
        .allocation_strategy(InstanceAllocationStrategy::Pooling(pool));
    config
}

fn create() -> Result<Engine, String> {
    let engine = Engine::new(&config()).map_err(|e| format!("{e:#}"))?;
    let ticker = engine.clone();
    std::thread::Builder::new()
        .name("homie-wasm-epoch".into())
        .spawn(move || {
            loop {
                std::thread::sleep(Duration::from_millis(TICK_MS));
                ticker.increment_epoch();
            }
        })
        .map_err(|e| format!("cannot start the epoch ticker thread: {e}"))?;
    Ok(engine)
}

/// A hash of everything in the engine's configuration that compiled code depends on.
pub(crate) fn config_hash(engine: &Engine) -> u64 {
    use std::hash::{DefaultHasher, Hash, Hasher};
    let mut hasher = DefaultHasher::new();
    engine.precompile_compatibility_hash().hash(&mut hasher);
    hasher.finish()
}
