#include "talus/core/interrupt.hpp"

#include <csignal>

#include "talus/core/error.hpp"

namespace talus {

namespace {
volatile std::sig_atomic_t g_requested = 0;

extern "C" void on_interrupt(int signal) {
    if (g_requested) {  // the second one: the default action (end the process)
        std::signal(signal, SIG_DFL);
        std::raise(signal);
        return;
    }
    g_requested = 1;
}
}  // namespace

InterruptHandlers::InterruptHandlers() : m_old_int(std::signal(SIGINT, on_interrupt)), m_old_term(std::signal(SIGTERM, on_interrupt)) {}

InterruptHandlers::~InterruptHandlers() {
    std::signal(SIGINT, m_old_int == SIG_ERR ? SIG_DFL : m_old_int);
    std::signal(SIGTERM, m_old_term == SIG_ERR ? SIG_DFL : m_old_term);
}

bool interrupt_requested() { return g_requested != 0; }

void clear_interrupt() { g_requested = 0; }

void throw_if_interrupted() {
    if (g_requested) throw Interrupted();
}

}  // namespace talus
