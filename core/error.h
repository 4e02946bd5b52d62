// An error as a value: what kind of thing went wrong and the words for a person, so a caller (and
// the exit code, common/exit_codes.h) goes by the kind and never by the message text.
#pragma once

#include <string>

namespace hotgauge {

// What the person who reads the message has to do about it. Each kind is one exit code
// (cli::exitCode); a new kind needs a row in that table first.
enum class ErrorKind {
    Failure,     // the work itself failed on good inputs: no board found, too few views, a peer down
    Usage,       // the command line is wrong
    Config,      // the configuration is wrong, or names a file that is not there
    NoInput,     // an input named on the command line is not there
    Data,        // an input is there but corrupt or unusable (an image, a recording, a model file)
    CantCreate,  // an output cannot be written
};

// Functions that can only fail return std::optional<Error> (nullopt: it worked); functions that
// make something return it next to an Error in a result struct.
struct Error {
    ErrorKind kind = ErrorKind::Failure;
    std::string text;  // names the file, field or frame to blame; no "program:" prefix
};

}  // namespace hotgauge
