#pragma once
// Ctrl-C and SIGTERM: the handler only sets a flag; every loop that can run long polls it. The
// run loop stops there with a checkpoint; other work (building a scene, a strength-reduction
// trial) throws Interrupted. A second signal while the first is being handled ends the process
// at once, as the user expects of a second Ctrl-C (every file is written whole or not at all).
namespace talus {

/// Handles SIGINT and SIGTERM while it lives, and restores the handlers it replaced (a library
/// user's, or the program's own around a run).
class InterruptHandlers {
public:
    InterruptHandlers();
    ~InterruptHandlers();
    InterruptHandlers(const InterruptHandlers&) = delete;
    InterruptHandlers& operator=(const InterruptHandlers&) = delete;

private:
    void (*m_old_int)(int);
    void (*m_old_term)(int);
};

bool interrupt_requested();
/// Forgets a request (after the run loop has stopped for it).
void clear_interrupt();
/// Throws Interrupted when a request is pending.
void throw_if_interrupted();

}  // namespace talus
