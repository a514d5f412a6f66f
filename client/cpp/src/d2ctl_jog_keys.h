#ifndef D2DELTA_CLIENT_CPP_SRC_D2CTL_JOG_KEYS_H_
#define D2DELTA_CLIENT_CPP_SRC_D2CTL_JOG_KEYS_H_

// Internal to d2ctl: the keyboard side of the interactive jog, free of the
// terminal so it can be tested. A terminal reports key presses, not
// releases: a held key arrives as a press, then (after the auto-repeat
// delay, typically 250-600 ms) as repeats every 30-50 ms. So a key counts as
// held until no repeat came within a window: long before the first repeat,
// short once repeats flow. Releasing a held key stops the axis within the
// short window; a single tap moves for at most the long one; space stops at
// once.

#include <cstdint>
#include <optional>
#include <string>

namespace d2delta::client::cli {

enum class JogKey {
  kLeft,
  kRight,
  kUp,
  kDown,
  kStop,  // space
  kQuit,  // q, Q, Ctrl-D
  kSpeed  // a digit: speed 10 %..90 %, 0: 100 %
};

struct JogKeyEvent {
  JogKey key;
  int speed_percent = 0;  // kSpeed
};

/// Turns terminal bytes into key events (arrow keys as ESC [ A..D or
/// ESC O A..D). Other bytes are ignored.
class JogKeyDecoder {
 public:
  std::optional<JogKeyEvent> Feed(char c) {
    if (state_ == 1) {
      state_ = (c == '[' || c == 'O') ? 2 : 0;
      return std::nullopt;
    }
    if (state_ == 2) {
      state_ = 0;
      switch (c) {
        case 'A':
          return JogKeyEvent{JogKey::kUp};
        case 'B':
          return JogKeyEvent{JogKey::kDown};
        case 'C':
          return JogKeyEvent{JogKey::kRight};
        case 'D':
          return JogKeyEvent{JogKey::kLeft};
        default:
          return std::nullopt;
      }
    }
    if (c == '\x1b') {
      state_ = 1;
      return std::nullopt;
    }
    if (c == ' ') return JogKeyEvent{JogKey::kStop};
    if (c == 'q' || c == 'Q' || c == '\x04') return JogKeyEvent{JogKey::kQuit};
    if (c >= '1' && c <= '9')
      return JogKeyEvent{JogKey::kSpeed, (c - '0') * 10};
    if (c == '0') return JogKeyEvent{JogKey::kSpeed, 100};
    return std::nullopt;
  }

 private:
  int state_ = 0;  // 0 plain, 1 after ESC, 2 after ESC [
};

/// Whether one direction key is held, from its presses' times.
class KeyHold {
 public:
  /// @param first_repeat_ns window after a press with no repeat yet;
  /// @param repeat_ns window once repeats arrive.
  KeyHold(int64_t first_repeat_ns, int64_t repeat_ns)
      : first_repeat_ns_(first_repeat_ns), repeat_ns_(repeat_ns) {}
  void Press(int64_t now_ns) {
    repeating_ = held_ && now_ns - last_ns_ <= first_repeat_ns_;
    held_ = true;
    last_ns_ = now_ns;
  }
  void Release() { held_ = repeating_ = false; }
  bool Held(int64_t now_ns) {
    if (held_ &&
        now_ns - last_ns_ > (repeating_ ? repeat_ns_ : first_repeat_ns_)) {
      Release();
    }
    return held_;
  }

 private:
  int64_t first_repeat_ns_, repeat_ns_;
  int64_t last_ns_ = 0;
  bool held_ = false, repeating_ = false;
};

}  // namespace d2delta::client::cli

#endif  // D2DELTA_CLIENT_CPP_SRC_D2CTL_JOG_KEYS_H_
