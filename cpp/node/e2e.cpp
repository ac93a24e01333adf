#include "node/e2e.hpp"

#include <cstring>

namespace clutchctl::node {

namespace {
// A counter more than half way round behind the latest accepted one went back: a second sender
// (or a reordering), not a loss. A loss that long (8 frames or more) trips the timeout anyway.
constexpr std::uint8_t kBackDelta = 8;
}  // namespace

const char* to_string(E2EState s) noexcept {
  switch (s) {
    case E2EState::NoData: return "no_data";
    case E2EState::Init: return "init";
    case E2EState::Valid: return "valid";
    case E2EState::Invalid: return "invalid";
  }
  return "?";
}

E2EStatus e2e_status(bool intact, can::CounterStatus counter) noexcept {
  if (!intact) return E2EStatus::Error;
  switch (counter) {
    case can::CounterStatus::Initial:
    case can::CounterStatus::Ok:
    case can::CounterStatus::OkSomeLost: return E2EStatus::Ok;
    case can::CounterStatus::Repeated: return E2EStatus::Repeated;
    case can::CounterStatus::WrongSequence: return E2EStatus::WrongSequence;
    case can::CounterStatus::Invalid: return E2EStatus::Error;
  }
  return E2EStatus::Error;
}

std::string E2EWindowParams::validate() const {
  std::string e = validate_fields(*this);
  if (!e.empty()) return e;
  const struct { const char* n; int v; } counts[] = {
      {"min_ok_init", min_ok_init},       {"max_error_init", max_error_init},
      {"min_ok_valid", min_ok_valid},     {"max_error_valid", max_error_valid},
      {"min_ok_invalid", min_ok_invalid}, {"max_error_invalid", max_error_invalid}};
  for (const auto& c : counts)
    if (c.v > window_size)
      return must_be(c.n, "at most window_size (" + std::to_string(window_size) + ")", std::to_string(c.v));
  if (sender_limit > sender_window)
    return must_be("sender_limit", "at most sender_window (" + std::to_string(sender_window) + ")",
                   std::to_string(sender_limit));
  return {};
}

// ---- E2E_SMCheck -------------------------------------------------------------------------

E2EStateMachine::E2EStateMachine(const E2EWindowParams& p) noexcept
    : size_(p.window_size < 1 ? 1 : (p.window_size > kE2EMaxWindow ? kE2EMaxWindow : p.window_size)),
      min_ok_init_(p.min_ok_init),
      max_err_init_(p.max_error_init),
      min_ok_valid_(p.min_ok_valid),
      max_err_valid_(p.max_error_valid),
      min_ok_invalid_(p.min_ok_invalid),
      max_err_invalid_(p.max_error_invalid) {
  reset();
}

void E2EStateMachine::reset() noexcept {
  for (E2EStatus& s : window_) s = E2EStatus::NotAvailable;
  top_ = ok_ = err_ = 0;
  state_ = E2EState::NoData;
}

// E2E_SMAddStatus: the status replaces the oldest slot; OkCount and ErrorCount follow.
void E2EStateMachine::add(E2EStatus s) noexcept {
  const E2EStatus old = window_[top_];
  if (old == E2EStatus::Ok) --ok_;
  if (old == E2EStatus::Error) --err_;
  window_[top_] = s;
  if (s == E2EStatus::Ok) ++ok_;
  if (s == E2EStatus::Error) ++err_;
  top_ = top_ + 1 == size_ ? 0 : top_ + 1;
}

E2EState E2EStateMachine::check(E2EStatus s) noexcept {
  switch (state_) {
    case E2EState::NoData:
      // Errors before the first good frame are not data: the stream has not started.
      if (s != E2EStatus::Error && s != E2EStatus::NotAvailable) {
        add(s);
        state_ = E2EState::Init;
      }
      break;
    case E2EState::Init:
      add(s);
      if (err_ > max_err_init_) state_ = E2EState::Invalid;
      else if (ok_ >= min_ok_init_) state_ = E2EState::Valid;
      break;
    case E2EState::Valid:
      add(s);
      if (!(err_ <= max_err_valid_ && ok_ >= min_ok_valid_)) state_ = E2EState::Invalid;
      break;
    case E2EState::Invalid:
      add(s);
      if (err_ <= max_err_invalid_ && ok_ >= min_ok_invalid_) state_ = E2EState::Valid;
      break;
  }
  return state_;
}

// ---- the stream monitor ------------------------------------------------------------------

E2EMonitor::E2EMonitor(const E2EWindowParams& p) noexcept
    : sm_(p), senders_(p.sender_window), lost_(p.loss_window),
      sender_limit_(p.sender_limit), loss_limit_(p.loss_limit) {}

void E2EMonitor::on_frame(bool intact, can::CounterStatus counter, const std::uint8_t d[8]) noexcept {
  const E2EStatus s = e2e_status(intact, counter);
  sm_.check(s);
  if (!intact) {  // a corrupted frame says nothing about who sent it; it arrived, so it is no loss
    if (garbled_ < 255) ++garbled_;
    return;
  }
  const std::uint8_t received = d[1] & 0x0Fu;
  const std::uint8_t delta = have_last_ ? can::counter_delta(last_[1] & 0x0Fu, received) : std::uint8_t{1};
  // Two-sender evidence: the same counter with other content (one genuine sender never does
  // that), or a counter that went back.
  bool evidence = false;
  if (s == E2EStatus::Repeated) evidence = std::memcmp(d + 1, last_ + 1, 7) != 0;
  else if (s == E2EStatus::WrongSequence) evidence = delta >= kBackDelta;
  senders_.push(evidence ? 1 : 0);
  if (evidence) ++conflicts_;
  if (s == E2EStatus::Ok || (s == E2EStatus::WrongSequence && !evidence)) {
    // The counter's gap, less the frames that came corrupted (the state machine counts those).
    const int gap = delta >= 1 && delta != 0xFF ? delta - 1 - garbled_ : 0;
    lost_.push(static_cast<std::uint8_t>(gap > 0 ? gap : 0));
    garbled_ = 0;
    std::memcpy(last_, d, 8);
    have_last_ = true;
  }
}

}  // namespace clutchctl::node
