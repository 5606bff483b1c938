// Errors the core raises.  DivergenceError: a run diverged (NaN state,
// inverted element, collapsing step); the message says where and when.
// Bound to snowtire.DivergenceError.
#pragma once
#include <stdexcept>

namespace snowtire {

class DivergenceError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace snowtire
