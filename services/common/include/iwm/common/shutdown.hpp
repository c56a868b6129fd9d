#pragma once
// SIGINT/SIGTERM turned into a flag that loops poll or wait on.

#include <chrono>

namespace iwm::common {

/// Installs SIGINT and SIGTERM handlers (idempotent).
void install_shutdown_handlers();
/// True once a signal arrived or request_shutdown() was called.
bool shutdown_requested();
void request_shutdown();
/// Sleeps up to `timeout`, returning early (true) when shutdown is requested.
bool wait_for_shutdown(std::chrono::milliseconds timeout);
/// Blocks until shutdown is requested (the main thread of a service while its node runs).
void block_until_shutdown();

}  // namespace iwm::common
