// A Modbus TCP server of its own (poll(), non-blocking sockets, per-connection buffers) serving a
// RegisterTable.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "io/modbus_table.h"

namespace hotgauge::io {

struct ModbusServerOptions {
    std::string bindAddress = "127.0.0.1";  // numeric IPv4 or IPv6
    int port = 1502;                        // 0 = any free port (tests): boundPort() says which
    int unitId = 1;             // requests for another unit id are not answered (dropped, counted)
    int maxClients = 16;        // at the cap, the connection idle longest gives way to a new one
    int idleTimeoutMs = 60000;  // a connection that completes no request this long is closed
    // A new connection counts as active this long before its first request (a PLC sends it a moment after
    // connecting): at the cap, older idle connections give way before it (docs/modbus.md).
    int firstRequestGraceMs = 2000;
    // Connections are logged at debug; at info one line per this period says how many came and how many
    // were closed at the cap, so a connection storm cannot flood the journal.
    int connectionSummaryMs = 10000;
    // A client that does not read its responses is closed once this much output waits for it (on top of
    // what the kernel's socket buffer holds).
    int maxPendingOutputBytes = 64 * 1024;
};

struct ModbusServerStats {
    int64_t clientsNow = 0, accepted = 0, closedIdle = 0, evicted = 0, requests = 0, exceptions = 0,
            malformed = 0, wrongUnit = 0;
    int64_t closedOverflow = 0;  // closed because their responses piled up unread
    int64_t closedByPeer = 0;    // closed by the client (or a socket error)
    // Requests refused with an exception, per cause (wrongUnit above: the ones not answered).
    int64_t badAddress = 0, badFunction = 0, badQuantity = 0;
    int64_t refusedByHandler = 0;  // a value the register map's write handler refused (03, 04)
};

// Thread-bound to its own thread once started; start(), stop(), stats() and boundPort() may be called from
// any thread. The table must outlive the server.
class ModbusServer {
  public:
    ModbusServer(RegisterTable& table, const ModbusServerOptions& options);
    ~ModbusServer();  // stop()
    ModbusServer(const ModbusServer&) = delete;
    ModbusServer& operator=(const ModbusServer&) = delete;

    // Binds and listens, then serves on its own thread. "" or an error saying what to do (port in use,
    // permission for ports below 1024, an address not on this machine).
    [[nodiscard]] std::string start();
    // Closes every connection and the listening socket; joins the thread. Idempotent.
    void stop();
    [[nodiscard]] int boundPort() const;
    [[nodiscard]] ModbusServerStats stats() const;
    // Called (from the server thread) when a client connects or goes (the daemon logs it at debug). Set
    // before start().
    void onClientChange(std::function<void(const std::string& peer, bool connected)> callback);

  private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

}  // namespace hotgauge::io
