// `ppd-diary serve`: the diary viewer over HTTP with libsoup 3 — the JSON
// API (api.hpp), the page's files compiled into the binary (GResource,
// tools/viewer/), and the clips from one folder (clip_files.hpp).
#pragma once

#include <string>
#include <vector>

namespace ppd::serve {

struct ServeOptions {
  std::string diary = "diary.db";
  // Loopback unless the user says otherwise: the diary is personal.
  std::string address = "127.0.0.1";
  int port = 8470;    // 0: any free port (printed)
  std::string clips;  // "" : the folder "clips" beside the diary
  // Names besides this machine's own that a request's Host may carry (the
  // name a router or DNS gives the machine), for a server off loopback.
  std::vector<std::string> allow_hosts;
  // Where the access token is kept ("" : a new one each run). Off loopback
  // a token is always needed; with a file, on loopback too.
  std::string token_file;
};

// Serves until SIGINT or SIGTERM; prints "serving DIARY at http://ADDRESS:PORT/"
// on stdout once listening. Returns the process's exit status.
int serveDiary(const ServeOptions& options);

}  // namespace ppd::serve
