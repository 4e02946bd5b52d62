// The third-party Modbus peers of tests/modbus on pymodbus, run with Debian's python3 (a pyenv or
// venv python3 first on PATH would not have pymodbus): the client script's command line, and the
// PLC stand-in (pymodbus_server.py) as a child process on 127.0.0.1.
#pragma once

#include <string>

#include "tests/modbus/raw_client.h"
#include "tests/support/child_process.h"
#include "tests/support/files.h"

namespace hotgauge::testsupport {

// pymodbus_client.py asking unit `unit` on 127.0.0.1:port for `ops` (its usage line says which);
// it prints one line per op.
inline std::string pymodbusClientCommand(int port, int unit, const std::string& ops) {
    return "/usr/bin/python3 " HOTGAUGE_MODBUS_SCRIPTS "/pymodbus_client.py " + std::to_string(port) + " " +
           std::to_string(unit) + " " + ops;
}

// pymodbus_server.py: 200 registers from 0 as both holding and input registers, any unit id.
// Started on `port` (0: a free one it picks), its stdout and stderr in dir/pymodbus.out and .err;
// killed when it goes out of scope.
class PymodbusServer {
  public:
    explicit PymodbusServer(const std::string& dir, int port = 0)
        : out_(dir + "/pymodbus.out"),
          err_(dir + "/pymodbus.err"),
          proc_({"/usr/bin/python3", HOTGAUGE_MODBUS_SCRIPTS "/pymodbus_server.py", std::to_string(port)},
                ChildProcess::streamsTo(out_, err_)) {
        // It prints "port N" once it listens.
        io::testing::waitUntil(
            [&] { return readText(out_).find('\n') != std::string::npos || !proc_.running(); });
        const std::string line = readText(out_);
        port_ = line.rfind("port ", 0) == 0 ? std::stoi(line.substr(5)) : 0;
    }

    // 0 when it did not start (its stderr says why).
    [[nodiscard]] int port() const { return port_; }
    [[nodiscard]] std::string address() const { return "127.0.0.1:" + std::to_string(port_); }
    [[nodiscard]] std::string errors() const { return readText(err_); }
    // Gone at once, as a PLC switched off.
    void kill() { proc_.kill(); }

  private:
    std::string out_;
    std::string err_;
    ChildProcess proc_;
    int port_ = 0;
};

}  // namespace hotgauge::testsupport
