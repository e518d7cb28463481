#pragma once
// The one exception type the library throws for bad input or a failed operation. Its message is a single
// line that names the file (or the argument) and what is wrong, so a CLI can print it as it is.
#include <stdexcept>
#include <string>

namespace shape {

class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace shape
