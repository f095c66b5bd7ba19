// Authentication and TLS (README, "Authentication and TLS"): a daemon with TLS on its TCP
// listener and a token file, with real certificates made here by openssl (Debian's openssl).
// Plaintext is refused when TLS is on, a missing or wrong token is UNAUTHENTICATED (CLI exit 9),
// another team's jobs and outputs do not exist for a caller, an admin token sees everything, the
// unix socket needs no token, mutual TLS refuses clients without a certificate from the CA, and
// changed certificate and token files are picked up without a restart.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
#include <fstream>
#include <mutex>
#include <thread>

#include "harness.h"

namespace probebake::it {
namespace {

using namespace std::chrono_literals;

constexpr const char* kTokenA = "lighting-token-0123456789abcdef";
constexpr const char* kTokenB = "props-token-0123456789abcdef0";
constexpr const char* kTokenAdmin = "ops-token-0123456789abcdef012";

void Run(const std::string& command) {
  ASSERT_EQ(std::system((command + " >/dev/null 2>&1").c_str()), 0) << command;
}

// A CA and certificates it signed, made in `dir` with openssl.
struct Pki {
  explicit Pki(const TempDir& dir, const std::string& name) : dir_(dir), ca(dir / (name + "-ca.pem")) {
    ca_key_ = dir / (name + "-ca.key");
    Run("openssl req -x509 -newkey rsa:2048 -nodes -days 2 -subj /CN=" + name + "-ca -keyout " +
        ca_key_ + " -out " + ca);
  }
  // A certificate for `cn` (server: with the loopback names as subject alternative names).
  std::pair<std::string, std::string> Issue(const std::string& cn, bool server) {
    const std::string key = dir_ / (cn + ".key"), csr = dir_ / (cn + ".csr"),
                      cert = dir_ / (cn + ".pem"), ext = dir_ / (cn + ".ext");
    WriteFile(ext, server ? "subjectAltName=IP:127.0.0.1,DNS:localhost\n"
                          : "extendedKeyUsage=clientAuth\n");
    Run("openssl req -newkey rsa:2048 -nodes -subj /CN=" + cn + " -keyout " + key + " -out " + csr);
    Run("openssl x509 -req -in " + csr + " -CA " + ca + " -CAkey " + ca_key_ +
        " -CAcreateserial -days 2 -extfile " + ext + " -out " + cert);
    return {cert, key};
  }
  const TempDir& dir_;
  std::string ca;
  std::string ca_key_;
};

std::shared_ptr<grpc::Channel> TlsChannel(const std::string& address, const std::string& ca,
                                          const std::string& cert = "",
                                          const std::string& key = "") {
  grpc::SslCredentialsOptions ssl;
  ssl.pem_root_certs = ReadFile(ca);
  if (!cert.empty()) {
    ssl.pem_cert_chain = ReadFile(cert);
    ssl.pem_private_key = ReadFile(key);
  }
  return grpc::CreateChannel(address, grpc::SslCredentials(ssl));
}

grpc::Status Info(const std::shared_ptr<grpc::Channel>& channel, const std::string& token = "") {
  auto stub = v1::ProbeBake::NewStub(channel);
  grpc::ClientContext ctx;
  ctx.set_deadline(std::chrono::system_clock::now() + 10s);
  if (!token.empty()) ctx.AddMetadata("authorization", std::string("Bearer ") + token);
  v1::ServerInfoRequest request;
  v1::ServerInfoResponse response;
  return stub->ServerInfo(&ctx, request, &response);
}

class AuthTest : public ::testing::Test {
 protected:
  void SetUp() override {
    pki_ = std::make_unique<Pki>(certs_, "studio");
    server_ = pki_->Issue("server", true);
    WriteFile(certs_ / "tokens.txt", std::string("# team tokens\nlighting ") + kTokenA +
                                         "\nprops " + kTokenB + "\nops " + kTokenAdmin +
                                         " admin\n");
  }
  std::vector<std::string> TlsFlags() {
    return {"--tls-cert-file", server_.first, "--tls-key-file", server_.second,
            "--auth-tokens-file", certs_ / "tokens.txt"};
  }
  TempDir certs_;
  std::unique_ptr<Pki> pki_;
  std::pair<std::string, std::string> server_;
};

TEST_F(AuthTest, TokensAndTlsKeepEachTeamsJobsItsOwn) {
  TempDir sock, work;
  Daemon d({"127.0.0.1:0", "unix:" + (sock / "d.sock")}, TlsFlags());
  const std::string tcp = d.addresses()[0];
  // Plaintext to the TLS listener: no answer.
  EXPECT_FALSE(Info(grpc::CreateChannel(tcp, grpc::InsecureChannelCredentials())).ok());
  const auto channel = TlsChannel(tcp, pki_->ca);
  EXPECT_EQ(Info(channel).error_code(), grpc::StatusCode::UNAUTHENTICATED);
  EXPECT_EQ(Info(channel, "not-a-known-token-at-all").error_code(),
            grpc::StatusCode::UNAUTHENTICATED);
  EXPECT_TRUE(Info(channel, kTokenA).ok());
  // The unix socket keeps its per-user permissions and needs no token.
  EXPECT_TRUE(Info(d.Channel(1)).ok());

  // The CLI: exit 9 without a token, the bake goes through with the team's token.
  WriteLatLongProbe(work / "probe.exr", 64, 32);
  WriteFile(work / "spec.json", kSmallSpec);
  const ProcessResult refused =
      RunProcess({PROBEBAKE_BIN, "bake", work / "probe.exr", "--spec", work / "spec.json", "--out",
                  work / "out", "--server", tcp, "--ca", pki_->ca},
                 {{"PROBEBAKE_TOKEN", std::nullopt}, {"PROBEBAKE_CONFIG", std::nullopt}});
  EXPECT_EQ(refused.exit_code, 9) << refused.err;
  // --version says the server answered and refused, not that none answered.
  const ProcessResult version =
      RunProcess({PROBEBAKE_BIN, "--version"}, {{"PROBEBAKE_TOKEN", std::nullopt},
                                                {"PROBEBAKE_CONFIG", std::nullopt},
                                                {"PROBEBAKE_SERVER", tcp},
                                                {"PROBEBAKE_CA", pki_->ca}});
  EXPECT_EQ(version.exit_code, 0) << version.err;
  EXPECT_NE(version.out.find("server: answered and refused the credentials"), std::string::npos)
      << version.out;
  const ProcessResult baked =
      RunProcess({PROBEBAKE_BIN, "bake", work / "probe.exr", "--spec", work / "spec.json", "--out",
                  work / "out", "--server", tcp, "--ca", pki_->ca, "--json"},
                 {{"PROBEBAKE_TOKEN", kTokenA}});
  ASSERT_EQ(baked.exit_code, 0) << baked.err;
  std::string job_id;
  v1::Digest output;
  for (const nlohmann::json& e : JsonLines(baked.out)) {
    if (e.contains("job_id") && job_id.empty()) job_id = e["job_id"].get<std::string>();
  }
  ASSERT_FALSE(job_id.empty()) << baked.out;

  auto stub = v1::ProbeBake::NewStub(channel);
  const auto get_job = [&](const char* token, v1::JobStatus* status) {
    grpc::ClientContext ctx;
    ctx.AddMetadata("authorization", std::string("Bearer ") + token);
    v1::GetJobRequest request;
    request.set_job_id(job_id);
    return stub->GetJob(&ctx, request, status);
  };
  v1::JobStatus mine;
  ASSERT_TRUE(get_job(kTokenA, &mine).ok());
  ASSERT_TRUE(mine.last_event().has_done());
  output = mine.last_event().done().outputs(0).digest();
  // Another team: the job and its outputs do not exist.
  v1::JobStatus theirs;
  const grpc::Status other = get_job(kTokenB, &theirs);
  EXPECT_EQ(other.error_code(), grpc::StatusCode::NOT_FOUND) << other.error_message();
  {
    grpc::ClientContext ctx;
    ctx.AddMetadata("authorization", std::string("Bearer ") + kTokenB);
    v1::CancelJobRequest request;
    request.set_job_id(job_id);
    v1::CancelJobResponse response;
    EXPECT_EQ(stub->CancelJob(&ctx, request, &response).error_code(), grpc::StatusCode::NOT_FOUND);
  }
  const auto fetch = [&](const char* token) {
    grpc::ClientContext ctx;
    ctx.AddMetadata("authorization", std::string("Bearer ") + token);
    v1::GetBlobRequest request;
    *request.mutable_digest() = output;
    auto reader = stub->GetBlob(&ctx, request);
    v1::BlobChunk chunk;
    while (reader->Read(&chunk)) {
    }
    return reader->Finish();
  };
  EXPECT_TRUE(fetch(kTokenA).ok());
  EXPECT_EQ(fetch(kTokenB).error_code(), grpc::StatusCode::NOT_FOUND);
  // The other team's probe is missing to a team that has not uploaded it.
  {
    grpc::ClientContext ctx;
    ctx.AddMetadata("authorization", std::string("Bearer ") + kTokenB);
    v1::FindMissingBlobsRequest request;
    *request.add_digests() = DigestOf(ReadFile(work / "probe.exr"));
    v1::FindMissingBlobsResponse response;
    ASSERT_TRUE(stub->FindMissingBlobs(&ctx, request, &response).ok());
    EXPECT_EQ(response.missing_digests_size(), 1);
  }
  const ProcessResult b_fetch =
      RunProcess({PROBEBAKE_BIN, "fetch", job_id, "--out", work / "b_out", "--server", tcp, "--ca",
                  pki_->ca, "--token", kTokenB});
  EXPECT_NE(b_fetch.exit_code, 0) << b_fetch.err;
  EXPECT_FALSE(std::filesystem::exists(work / "b_out"));
  // An admin token sees every job and output.
  v1::JobStatus admin;
  EXPECT_TRUE(get_job(kTokenAdmin, &admin).ok());
  EXPECT_TRUE(fetch(kTokenAdmin).ok());
  EXPECT_EQ(d.Stop(), 0);
}

// Naming a digest proves nothing: a client that has not uploaded a blob is not told it is there
// and is not granted it until it has sent the bytes. And a client sharing another's job (an
// identical request) cannot cancel it from under that client.
TEST_F(AuthTest, NamingADigestGrantsNothingAndACoOwnerCannotCancelAnothersJob) {
  Daemon d({"127.0.0.1:0"}, TlsFlags());
  const std::string tcp = d.addresses()[0];
  auto stub = v1::ProbeBake::NewStub(TlsChannel(tcp, pki_->ca));
  TempDir work;
  WriteLatLongProbe(work / "probe.exr", 64, 32);
  const std::string probe = ReadFile(work / "probe.exr");
  const auto upload = [&](const char* token, bool send_bytes, v1::UploadBlobResponse* response) {
    grpc::ClientContext ctx;
    ctx.AddMetadata("authorization", std::string("Bearer ") + token);
    auto writer = stub->UploadBlob(&ctx, response);
    v1::UploadBlobRequest r;
    *r.mutable_digest() = DigestOf(probe);
    if (send_bytes) r.set_data(probe);
    writer->Write(r);
    writer->WritesDone();
    return writer->Finish();
  };
  v1::UploadBlobResponse a_response, b_response;
  ASSERT_TRUE(upload(kTokenA, true, &a_response).ok());
  const grpc::Status named = upload(kTokenB, false, &b_response);
  EXPECT_FALSE(named.ok() && b_response.already_present()) << "a digest alone was accepted";
  {
    grpc::ClientContext ctx;
    ctx.AddMetadata("authorization", std::string("Bearer ") + kTokenB);
    v1::GetBlobRequest request;
    *request.mutable_digest() = DigestOf(probe);
    auto reader = stub->GetBlob(&ctx, request);
    v1::BlobChunk chunk;
    while (reader->Read(&chunk)) {
    }
    EXPECT_EQ(reader->Finish().error_code(), grpc::StatusCode::NOT_FOUND);
  }
  // With the bytes, B has the blob too, and an identical request joins A's running job.
  ASSERT_TRUE(upload(kTokenB, true, &b_response).ok());
  std::string job_id;
  std::mutex mutex;
  StreamOutcome a_stream;
  std::thread a_bake([&] {
    grpc::ClientContext ctx;
    ctx.AddMetadata("authorization", std::string("Bearer ") + kTokenA);
    auto reader = stub->Bake(&ctx, MakeRequest(probe, kSlowSpec));
    v1::BakeEvent e;
    while (reader->Read(&e)) {
      std::lock_guard lock(mutex);
      if (job_id.empty()) job_id = e.job_id();
      a_stream.events.push_back(e);
    }
    a_stream.status = reader->Finish();
  });
  ASSERT_TRUE(WaitFor(
      [&] {
        std::lock_guard lock(mutex);
        return !job_id.empty();
      },
      30s));
  {
    // B's identical request attaches to the job; B then leaves and asks for a cancel with no
    // attachment (or with A's stream's id, 1): A still waits, so B is only detached.
    grpc::ClientContext ctx;
    ctx.AddMetadata("authorization", std::string("Bearer ") + kTokenB);
    auto reader = stub->Bake(&ctx, MakeRequest(probe, kSlowSpec));
    v1::BakeEvent e;
    ASSERT_TRUE(reader->Read(&e));
    EXPECT_EQ(e.job_id(), job_id);
    ctx.TryCancel();
    reader->Finish();
  }
  for (const std::uint64_t attachment : {std::uint64_t{0}, std::uint64_t{1}}) {
    grpc::ClientContext ctx;
    ctx.AddMetadata("authorization", std::string("Bearer ") + kTokenB);
    v1::CancelJobRequest request;
    request.set_job_id(job_id);
    request.set_attachment(attachment);
    v1::CancelJobResponse response;
    ASSERT_TRUE(stub->CancelJob(&ctx, request, &response).ok());
    EXPECT_TRUE(response.detached()) << "attachment " << attachment;
  }
  a_bake.join();
  EXPECT_TRUE(a_stream.status.ok()) << a_stream.status.error_message();
  EXPECT_EQ(d.Stop(), 0);
}

// A token file or TLS configuration the daemon cannot use stops it at start (exit 2), naming the
// key and the line, instead of serving with fewer tokens than the operator wrote.
TEST_F(AuthTest, BadTokenFilesAndTlsSettingsAreConfigErrors) {
  const struct {
    const char* text;
    const char* message;
  } cases[] = {
      {"lighting short\n", "tokens.bad:1: the token is shorter than 16 characters"},
      {"# ok\nlocal local-token-0123456789abc\n", "tokens.bad:2: the client name \"local\" is reserved"},
      {"ops ops-token-0123456789abcdef0 root\n", "tokens.bad:1: unknown role \"root\""},
      {"a same-token-0123456789abcdef\nb same-token-0123456789abcdef\n",
       "tokens.bad:2: the token is given twice"},
      {"lighting\n", "tokens.bad:1: expected \"<client> <token> [admin]\""},
  };
  for (const auto& c : cases) {
    WriteFile(certs_ / "tokens.bad", c.text);
    const ProcessResult r = RunProcess({PROBEBAKED_BIN, "serve", "--listen", "127.0.0.1:0",
                                        "--auth-tokens-file", certs_ / "tokens.bad"},
                                       {}, std::chrono::seconds(20));
    EXPECT_EQ(r.exit_code, 2) << c.text << r.err;
    EXPECT_NE(r.err.find("auth_tokens_file"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find(c.message), std::string::npos) << r.err;
  }
  const ProcessResult no_key = RunProcess(
      {PROBEBAKED_BIN, "serve", "--listen", "127.0.0.1:0", "--tls-cert-file", server_.first},
      {}, std::chrono::seconds(20));
  EXPECT_EQ(no_key.exit_code, 2) << no_key.err;
  EXPECT_NE(no_key.err.find("tls_key_file"), std::string::npos) << no_key.err;
  const ProcessResult ca_alone = RunProcess(
      {PROBEBAKED_BIN, "serve", "--listen", "127.0.0.1:0", "--tls-client-ca-file", pki_->ca},
      {}, std::chrono::seconds(20));
  EXPECT_EQ(ca_alone.exit_code, 2) << ca_alone.err;
  EXPECT_NE(ca_alone.err.find("tls_client_ca_file"), std::string::npos) << ca_alone.err;
}

// The CLI's client config file supplies the server, the token and the CA when neither flags nor
// the environment do; an unknown key in it is an error naming the file and the key.
TEST_F(AuthTest, ClientConfigFileSuppliesServerTokenAndCa) {
  Daemon d({"127.0.0.1:0"}, TlsFlags());
  WriteFile(certs_ / "client.json", nlohmann::json{{"server", d.addresses()[0]},
                                                   {"token", kTokenA},
                                                   {"ca", pki_->ca}}
                                        .dump());
  const EnvChanges env = {{"PROBEBAKE_CONFIG", certs_ / "client.json"},
                          {"PROBEBAKE_TOKEN", std::nullopt},
                          {"PROBEBAKE_SERVER", std::nullopt},
                          {"PROBEBAKE_CA", std::nullopt}};
  const ProcessResult info = RunProcess({PROBEBAKE_BIN, "info"}, env);
  EXPECT_EQ(info.exit_code, 0) << info.err;
  // A flag wins over the file: a wrong token on the command line is refused.
  const ProcessResult flag =
      RunProcess({PROBEBAKE_BIN, "info", "--token", "not-a-known-token-at-all"}, env);
  EXPECT_EQ(flag.exit_code, 9) << flag.err;
  WriteFile(certs_ / "client.json", R"({"server": "127.0.0.1:1", "tokne": "x"})");
  const ProcessResult typo = RunProcess({PROBEBAKE_BIN, "info"}, env);
  EXPECT_NE(typo.exit_code, 0);
  EXPECT_NE(typo.err.find("tokne: unknown key"), std::string::npos) << typo.err;
  EXPECT_EQ(d.Stop(), 0);
}

TEST_F(AuthTest, MutualTlsNeedsAClientCertificateFromTheCa) {
  const auto client = pki_->Issue("artist", false);
  TempDir other_dir;
  Pki other(other_dir, "elsewhere");
  const auto stranger = other.Issue("stranger", false);
  std::vector<std::string> flags = TlsFlags();
  flags.insert(flags.end(), {"--tls-client-ca-file", pki_->ca});
  Daemon d({"127.0.0.1:0"}, flags);
  const std::string tcp = d.addresses()[0];
  EXPECT_FALSE(Info(TlsChannel(tcp, pki_->ca), kTokenA).ok());
  EXPECT_FALSE(Info(TlsChannel(tcp, pki_->ca, stranger.first, stranger.second), kTokenA).ok());
  EXPECT_TRUE(Info(TlsChannel(tcp, pki_->ca, client.first, client.second), kTokenA).ok());
  // The CLI with --cert and --key.
  const ProcessResult info = RunProcess({PROBEBAKE_BIN, "info", "--server", tcp, "--ca", pki_->ca,
                                         "--cert", client.first, "--key", client.second,
                                         "--token", kTokenA});
  EXPECT_EQ(info.exit_code, 0) << info.err;
  EXPECT_EQ(d.Stop(), 0);
}

TEST_F(AuthTest, ChangedCertificateAndTokenFilesArePickedUp) {
  Daemon d({"127.0.0.1:0"}, TlsFlags());
  const std::string tcp = d.addresses()[0];
  EXPECT_TRUE(Info(TlsChannel(tcp, pki_->ca), kTokenA).ok());
  // A new token, written the way an operator would (a new file moved into place).
  const std::string fresh = "newteam-token-0123456789abcdef";
  WriteFile(certs_ / "tokens.new", std::string("lighting ") + kTokenA + "\nnewteam " + fresh + "\n");
  std::filesystem::rename(certs_ / "tokens.new", certs_ / "tokens.txt");
  EXPECT_TRUE(WaitFor([&] { return Info(TlsChannel(tcp, pki_->ca), fresh).ok(); }, 10s));
  EXPECT_EQ(Info(TlsChannel(tcp, pki_->ca), kTokenB).error_code(),
            grpc::StatusCode::UNAUTHENTICATED);
  // A certificate from a new CA replaces the old one in place: new connections see it.
  TempDir next_dir;
  Pki next(next_dir, "rotated");
  const auto rotated = next.Issue("server2", true);
  std::filesystem::copy_file(rotated.second, server_.second,
                             std::filesystem::copy_options::overwrite_existing);
  std::filesystem::copy_file(rotated.first, server_.first,
                             std::filesystem::copy_options::overwrite_existing);
  EXPECT_TRUE(WaitFor([&] { return Info(TlsChannel(tcp, next.ca), kTokenA).ok(); }, 30s));
  EXPECT_EQ(d.Stop(), 0);
}

}  // namespace
}  // namespace probebake::it
