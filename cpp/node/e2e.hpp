// E2E supervision of one received frame stream (docs/SAFETY.md, "E2E state machine"), as the
// AUTOSAR E2E library does it on top of the per-frame check (CRC, counter):
//  - the E2E state machine (E2E_SMCheck, AUTOSAR SWS E2E Library R4.2): each frame's status in a
//    sliding window, states NoData / Init / Valid / Invalid from minimum-OK and maximum-error
//    counts in it, so intermittent corruption trips where a run of consecutive errors never forms;
//  - a two-sender monitor: a second sender on the ID shows as a repeated counter with other
//    content (the forger's genuine + 1 frames make every genuine one "repeated") or as a counter
//    that jumps back; so many of them in a window mean two senders;
//  - a frame loss monitor: frames lost by the counter's account (accepted gaps) in a window.
// Fixed-size state, no allocation, no throw, deterministic: integer arithmetic only.
#pragma once

#include <cstdint>
#include <string>

#include "can/frames.hpp"
#include "model/fields.hpp"

namespace clutchctl::node {

// E2E_P_*: the profile-independent outcome of one frame's check. Only Ok and Error count in
// the state machine's window; Repeated and WrongSequence take a slot and count as neither.
enum class E2EStatus : std::uint8_t { NotAvailable = 0, Ok = 1, Repeated = 2, WrongSequence = 3, Error = 4 };
// E2E_SM_*: numerically the supervisor frame's SUP_*E2EState.
enum class E2EState : std::uint8_t { NoData = 0, Init = 1, Valid = 2, Invalid = 3 };
const char* to_string(E2EState s) noexcept;

// One frame's profile status from the frame check and the counter check (E2E_P01MapStatusToSM):
// a frame that failed decoding (DLC, CRC, counter 15, undefined code) is Error; an initial, next
// or gapped-but-accepted counter is Ok.
E2EStatus e2e_status(bool intact, can::CounterStatus counter) noexcept;

constexpr int kE2EMaxWindow = 63;     // the supervisor frame's 6-bit counts hold a whole window
constexpr int kLossMaxWindow = 255;

// One stream's window limits (config: safety.e2e.sensor.<field>, safety.e2e.reference.<field>).
// Windows count frames, not ticks: the sensor's 20 frames are 20 ms, the reference's 200 ms.
struct E2EWindowParams {
  int window_size = 20;        // WindowSize: frames in the state machine's window
  int min_ok_init = 15;        // MinOkStateInit: OK frames that take Init to Valid
  int max_error_init = 1;      // MaxErrorStateInit: more errors take Init to Invalid
  // MinOkStateValid / MaxErrorStateValid: Valid stays Valid with at least this many OK and at
  // most this many erroneous frames in the window. 15 of 20: a forger whose frames make every
  // other genuine one "repeated" leaves 10 OK frames and trips even without the sender monitor.
  int min_ok_valid = 15;
  int max_error_valid = 2;
  // MinOkStateInvalid / MaxErrorStateInvalid: back to Valid with at most 2 slots of the window
  // not OK; the supervisor's recovery_frames (good frames in a row) follow on top.
  int min_ok_invalid = 18;
  int max_error_invalid = 2;
  int sender_window = 20;      // frames over which the two-sender evidence is counted
  int sender_limit = 3;        // conflicting duplicates or counter jumps back in it: two senders
  int loss_window = 100;       // received frames over which lost frames are counted
  int loss_limit = 20;         // lost frames in it: persistent frame loss

  template <class F> static void for_each_field(F&& fn) {
    using namespace field;
    using S = E2EWindowParams;
    constexpr double w = kE2EMaxWindow;
    fn(range("window_size", "", 1.0, w, "E2E state machine window (WindowSize) [frames]"), &S::window_size);
    fn(range("min_ok_init", "", 1.0, w, "OK frames in the window that take Init to Valid (MinOkStateInit)"),
       &S::min_ok_init);
    fn(range("max_error_init", "", 0.0, w, "errors in the window above which Init turns Invalid (MaxErrorStateInit)"),
       &S::max_error_init);
    fn(range("min_ok_valid", "", 1.0, w, "OK frames in the window Valid needs (MinOkStateValid)"), &S::min_ok_valid);
    fn(range("max_error_valid", "", 0.0, w, "errors in the window Valid tolerates (MaxErrorStateValid)"),
       &S::max_error_valid);
    fn(range("min_ok_invalid", "", 1.0, w, "OK frames in the window that take Invalid to Valid (MinOkStateInvalid)"),
       &S::min_ok_invalid);
    fn(range("max_error_invalid", "", 0.0, w, "errors in the window Invalid to Valid tolerates (MaxErrorStateInvalid)"),
       &S::max_error_invalid);
    fn(range("sender_window", "", 1.0, w, "frames over which two-sender evidence is counted"), &S::sender_window);
    fn(range("sender_limit", "", 1.0, w,
             "conflicting duplicates (same counter, other content) or counter jumps back in it that mean two senders"),
       &S::sender_limit);
    fn(range("loss_window", "", 1.0, kLossMaxWindow, "received frames over which lost frames are counted"),
       &S::loss_window);
    fn(range("loss_limit", "", 1.0, 14.0 * kLossMaxWindow, "lost frames in it that trip (persistent frame loss)"),
       &S::loss_limit);
  }
  // The field limits, then every count within its window.
  std::string validate() const;
};

// Both streams' windows and the CRC variant (config: safety.e2e.*).
struct E2EParams {
  can::E2EProfile profile = can::E2EProfile::Clutchctl;  // CRC init / xor: clutchctl or autosar_p1
  E2EWindowParams sensor;
  // The reference acts on the first piece of two-sender evidence (sender_limit 1): a genuine
  // TCU never repeats a counter with other content nor steps it back, and a forged target that
  // waited for the third (300 ms at 100 ms between forgeries) moved the piston each time.
  E2EWindowParams reference = first_evidence();

  template <class F> static void for_each_field(F&& fn) {
    using namespace field;
    using S = E2EParams;
    fn(range("profile", "", 0.0, 1.0,
             "E2E CRC variant: clutchctl (CRC-8 SAE J1850, init and xor 0xFF) or autosar_p1 (AUTOSAR E2E "
             "profile 1: init and xor 0x00); same byte positions",
             0, "\"clutchctl\" or \"autosar_p1\""),
       &S::profile);
    fn(plain("sensor", "the sensor stream's E2E windows"), &S::sensor);
    fn(plain("reference", "the reference stream's E2E windows"), &S::reference);
  }
  std::string validate() const { return validate_fields(*this); }

 private:
  static E2EWindowParams first_evidence() noexcept {
    E2EWindowParams p;
    p.sender_limit = 1;
    return p;
  }
};

// E2E_SMCheck over a window of kE2EMaxWindow slots at most; counts kept incrementally.
class E2EStateMachine {
 public:
  explicit E2EStateMachine(const E2EWindowParams& p) noexcept;
  void reset() noexcept;  // E2E_SMCheckInit: NoData, window empty
  E2EState check(E2EStatus s) noexcept;
  E2EState state() const noexcept { return state_; }
  int ok_count() const noexcept { return ok_; }
  int error_count() const noexcept { return err_; }

 private:
  void add(E2EStatus s) noexcept;
  int size_, min_ok_init_, max_err_init_, min_ok_valid_, max_err_valid_, min_ok_invalid_, max_err_invalid_;
  E2EStatus window_[kE2EMaxWindow];
  int top_ = 0, ok_ = 0, err_ = 0;
  E2EState state_ = E2EState::NoData;
};

// Sum of the last n values pushed (n <= N), O(1) per push.
template <int N> class WindowSum {
 public:
  explicit WindowSum(int n) noexcept : n_(n < 1 ? 1 : (n > N ? N : n)) { reset(); }
  void reset() noexcept {
    for (auto& v : ring_) v = 0;
    head_ = sum_ = 0;
  }
  void push(std::uint8_t v) noexcept {
    sum_ += static_cast<int>(v) - static_cast<int>(ring_[head_]);
    ring_[head_] = v;
    head_ = head_ + 1 == n_ ? 0 : head_ + 1;
  }
  int sum() const noexcept { return sum_; }

 private:
  int n_;
  std::uint8_t ring_[N];
  int head_ = 0, sum_ = 0;
};

// The E2E supervision of one stream: state machine, two-sender and loss monitors, fed by the
// controller node's receive path once per frame of the stream's ID.
class E2EMonitor {
 public:
  explicit E2EMonitor(const E2EWindowParams& p) noexcept;
  // `intact`: the frame decoded (DLC, CRC, counter < 15, codes); `counter`: the counter check's
  // verdict on it (meaningless when not intact); `d`: its 8 bytes.
  void on_frame(bool intact, can::CounterStatus counter, const std::uint8_t d[8]) noexcept;

  E2EState state() const noexcept { return sm_.state(); }
  const E2EStateMachine& machine() const noexcept { return sm_; }
  bool invalid() const noexcept { return sm_.state() == E2EState::Invalid; }
  bool two_senders() const noexcept { return senders_.sum() >= sender_limit_; }
  bool lossy() const noexcept { return lost_.sum() >= loss_limit_; }
  int lost() const noexcept { return lost_.sum(); }
  std::uint64_t conflicts() const noexcept { return conflicts_; }  // two-sender evidence since start

 private:
  E2EStateMachine sm_;
  WindowSum<kE2EMaxWindow> senders_;
  WindowSum<kLossMaxWindow> lost_;
  int sender_limit_, loss_limit_;
  std::uint8_t last_[8] = {0, 0, 0, 0, 0, 0, 0, 0};  // the latest accepted frame
  bool have_last_ = false;
  int garbled_ = 0;  // corrupted frames since the latest accepted one
  std::uint64_t conflicts_ = 0;
};

}  // namespace clutchctl::node
