#include "service/auth.h"

#include <fstream>
#include <sstream>
#include <stdexcept>

namespace probebake::service {

namespace {

// "Bearer <token>" from the call's authorization metadata, or "".
std::string BearerToken(const grpc::CallbackServerContext& context) {
  const auto& md = context.client_metadata();
  const auto it = md.find("authorization");
  if (it == md.end()) return {};
  const std::string value(it->second.data(), it->second.size());
  constexpr std::string_view kPrefix = "Bearer ";
  if (value.size() <= kPrefix.size() || value.compare(0, kPrefix.size(), kPrefix) != 0) return {};
  return value.substr(kPrefix.size());
}

// The peer's address without its port ("ipv4:127.0.0.1").
std::string PeerHost(const std::string& peer) {
  const std::size_t colon = peer.rfind(':');
  return colon == std::string::npos || colon < 5 ? peer : peer.substr(0, colon);
}

}  // namespace

TokenTable::TokenTable(std::string path) : path_(std::move(path)) {
  if (!path_.empty()) Load();
}

void TokenTable::Load() {
  std::error_code ec;
  const auto mtime = std::filesystem::last_write_time(path_, ec);
  std::ifstream in(path_);
  if (ec || !in) throw std::runtime_error(path_ + ": cannot read the token file");
  std::unordered_map<std::string, Caller> table;
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    if (const std::size_t hash = line.find('#'); hash != std::string::npos) line.resize(hash);
    std::istringstream words(line);
    std::string client, token, role, extra;
    if (!(words >> client)) continue;
    const auto bad = [&](const std::string& what) {
      return std::runtime_error(path_ + ":" + std::to_string(number) + ": " + what);
    };
    if (!(words >> token)) throw bad("expected \"<client> <token> [admin]\"");
    if (words >> role && role != "admin") throw bad("unknown role \"" + role + "\" (only admin)");
    if (words >> extra) throw bad("expected \"<client> <token> [admin]\"");
    if (token.size() < 16) throw bad("the token is shorter than 16 characters");
    // Names the daemon gives callers without a token cannot be a token's.
    if (client == "local" || client.rfind("ipv4:", 0) == 0 || client.rfind("ipv6:", 0) == 0 ||
        client.rfind("unix", 0) == 0) {
      throw bad("the client name \"" + client + "\" is reserved (local, unix..., ipv4:..., ipv6:...)");
    }
    if (!table.emplace(token, Caller{client, role == "admin"}).second)
      throw bad("the token is given twice");
  }
  std::lock_guard lock(mutex_);
  by_token_ = std::move(table);
  mtime_ = mtime;
  size_ = std::filesystem::file_size(path_, ec);
}

std::string TokenTable::ReloadIfChanged() {
  if (path_.empty()) return {};
  std::error_code ec;
  const auto mtime = std::filesystem::last_write_time(path_, ec);
  const auto size = ec ? 0 : std::filesystem::file_size(path_, ec);
  {
    std::lock_guard lock(mutex_);
    if (ec) {
      if (missing_reported_) return {};
      missing_reported_ = true;
      return path_ + ": cannot read the token file (" + ec.message() + ")";
    }
    missing_reported_ = false;
    if (mtime == mtime_ && size == size_) return {};
  }
  try {
    Load();
  } catch (const std::exception& e) {
    std::lock_guard lock(mutex_);
    mtime_ = mtime;  // reported once; the old table stays
    size_ = size;
    return e.what();
  }
  return {};
}

std::optional<Caller> TokenTable::Find(const std::string& token) const {
  std::lock_guard lock(mutex_);
  const auto it = by_token_.find(token);
  if (it == by_token_.end()) return std::nullopt;
  return it->second;
}

std::size_t TokenTable::size() const {
  std::lock_guard lock(mutex_);
  return by_token_.size();
}

std::optional<Caller> Authenticate(const grpc::CallbackServerContext& context,
                                   const TokenTable& tokens, grpc::Status* status) {
  const std::string peer = context.peer();
  if (peer.rfind("unix:", 0) == 0) return Caller{"local", true};
  if (!tokens.enabled()) return Caller{PeerHost(peer), true};
  const std::string token = BearerToken(context);
  if (token.empty()) {
    *status = grpc::Status(grpc::StatusCode::UNAUTHENTICATED,
                           "this server needs a bearer token (probebake --token, "
                           "$PROBEBAKE_TOKEN)");
    return std::nullopt;
  }
  auto caller = tokens.Find(token);
  if (!caller) {
    *status = grpc::Status(grpc::StatusCode::UNAUTHENTICATED, "the bearer token is not known");
  }
  return caller;
}

void BlobGrants::Grant(const std::string& client, const std::string& hash) {
  std::lock_guard lock(mutex_);
  const auto key = std::make_pair(client, hash);
  if (const auto it = index_.find(key); it != index_.end()) {
    order_.splice(order_.end(), order_, it->second);  // most recent last
    return;
  }
  order_.push_back(key);
  index_.emplace(key, std::prev(order_.end()));
  while (order_.size() > max_entries_) {
    index_.erase(order_.front());
    order_.pop_front();
  }
}

bool BlobGrants::Allowed(const Caller& caller, const std::string& hash) const {
  if (caller.admin) return true;
  std::lock_guard lock(mutex_);
  return index_.contains(std::make_pair(caller.client, hash));
}

std::size_t BlobGrants::size() const {
  std::lock_guard lock(mutex_);
  return order_.size();
}

}  // namespace probebake::service
