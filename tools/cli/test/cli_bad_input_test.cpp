// Every `proxfusion` command, as a user runs it, fed what users feed it by mistake: a missing
// file, an empty file, a truncated file, a file of the wrong kind, wrong numbers, wrong or missing
// arguments. Exit codes (tools/cli/cli.h, README "The command line"): --help 0, a bad argument 2
// with the usage and a reason, a bad file 1 with a message naming the file; never a crash.
// One test suite per command; ctest runs each as its own test (cli_<command>).
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>

namespace {

const std::string kData = PROXFUSION_SHARED_DATA_DIR;
const std::string kSource = PROXFUSION_SOURCE_DIR;

struct Result {
  int status = -1;  // the exit code; 128 + N when killed by signal N
  std::string out, err;
};

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

void write_file(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << bytes;
}

// The files of every test, made once in a folder of this process.
class Files {
 public:
  static const Files& get() {
    static const Files files;
    return files;
  }
  std::string dir;
  std::string missing, empty, photo, truncated_photo, cloud_as_image;
  std::string truncated_pcd, truncated_binary_pcd, truncated_ascii_pcd, header_after_data_pcd, blank_header_line_pcd,
      tiny_pcd;
  std::string truncated_textproto, wrong_field_textproto;
  std::string truncated_csv, truncated_json, truncated_xml, garbage_pb;

 private:
  Files() {
    char pattern[] = "/tmp/proxfusion_cli_test_XXXXXX";
    dir = mkdtemp(pattern);
    missing = dir + "/does_not_exist.pcd";
    empty = dir + "/empty.pcd";
    write_file(empty, "");
    // A photo (JPEG bytes) under the name a user gave it.
    const std::string jpeg = read_file(kData + "/apriltag/34085369442_304b6bafd9_c.jpg");
    photo = dir + "/photo.png";
    write_file(photo, jpeg);
    truncated_photo = dir + "/truncated.jpg";
    write_file(truncated_photo, jpeg.substr(0, 600));
    cloud_as_image = kData + "/pcl/milk.pcd";
    // PCL's real scene cut after its header and part of its compressed block.
    truncated_pcd = dir + "/truncated.pcd";
    write_file(truncated_pcd, read_file(kData + "/pcl/milk_cartoon_all_small_clorox.pcd").substr(0, 4000));
    const std::string header =
        "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 1000\nHEIGHT 1\n"
        "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS 1000\n";
    truncated_binary_pcd = dir + "/truncated_binary.pcd";
    write_file(truncated_binary_pcd, header + "DATA binary\n" + std::string(120, '\0'));
    truncated_ascii_pcd = dir + "/truncated_ascii.pcd";
    write_file(truncated_ascii_pcd, header + "DATA ascii\n0 0 1\n0.1 0 1\n");
    // tools/fuzz.sh pcd's crash: header keywords after DATA, which PCL reads as header (exit 139).
    header_after_data_pcd = dir + "/header_after_data.pcd";
    write_file(header_after_data_pcd, header + "DATA ascii\nVERSION 0.7\nFIELDS\n");
    // Its second: a header line that starts with a blank, where PCL ends the header (exit 139).
    blank_header_line_pcd = dir + "/blank_header_line.pcd";
    write_file(blank_header_line_pcd, " \n" + header + "DATA ascii\n0 0 1\n");
    // A valid cloud of three points: too few for any table or model.
    tiny_pcd = dir + "/tiny.pcd";
    write_file(tiny_pcd,
               "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 3\nHEIGHT 1\nPOINTS 3\n"
               "DATA ascii\n0 0 1\n0.1 0 1\n0 0.1 1\n");
    const std::string scene = read_file(kSource + "/deploy/scenes/cubes.textproto");
    truncated_textproto = dir + "/truncated.textproto";
    write_file(truncated_textproto, scene.substr(0, scene.find("random_layout") + 30));
    wrong_field_textproto = dir + "/wrong_field.textproto";
    write_file(wrong_field_textproto, "no_such_field: 3\n");
    truncated_csv = dir + "/truncated.csv";
    write_file(truncated_csv, "sensor,distance_m,count\n0,0.0025,41000\n0,0.00");
    truncated_json = dir + "/truncated.json";
    write_file(truncated_json, "{\"width\": 640, \"height\": 480, \"fx\": 57");
    truncated_xml = dir + "/truncated.xml";
    write_file(truncated_xml, read_file(kSource + "/deploy/dds/profiles.xml").substr(0, 300));
    garbage_pb = dir + "/garbage.pb";
    write_file(garbage_pb, std::string("\xff\xff\xff\xff\x0f garbage", 13));
  }
  ~Files() { std::system(("rm -rf '" + dir + "'").c_str()); }
};

// Runs `program` (a file in the build's bin folder) with `arguments`.
Result run_program(const std::string& program, const std::string& arguments) {
  const Files& files = Files::get();
  const std::string out = files.dir + "/stdout", err = files.dir + "/stderr";
  const std::string command =
      std::string(PROXFUSION_BIN_DIR) + "/" + program + " " + arguments + " >" + out + " 2>" + err + " </dev/null";
  const int status = std::system(command.c_str());
  Result result;
  result.status = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  result.out = read_file(out);
  result.err = read_file(err);
  return result;
}

Result run(const std::string& arguments) { return run_program("proxfusion", arguments); }

std::string explain(const std::string& arguments, const Result& r) {
  return "proxfusion " + arguments + "\n  exit " + std::to_string(r.status) + "\n  stdout: " + r.out.substr(0, 800) +
         "\n  stderr: " + r.err.substr(0, 800);
}

// The usage on stdout, exit 0.
void expect_help(const std::string& command) {
  const Result r = run(command + " --help");
  EXPECT_EQ(r.status, 0) << explain(command + " --help", r);
  EXPECT_EQ(r.out.rfind("usage: proxfusion " + command, 0), 0u) << explain(command + " --help", r);
  const Result h = run("help " + command);
  EXPECT_EQ(h.status, 0) << explain("help " + command, h);
  EXPECT_EQ(h.out, r.out);
}

// No bytes of a bad file reach the terminal: no control characters, no bytes that are never UTF-8.
void expect_printable(const std::string& arguments, const Result& r) {
  for (const char c : r.err) {
    const auto u = static_cast<unsigned char>(c);
    if ((u < 0x20 && c != '\n') || u == 0x7F || u >= 0xF8) {
      ADD_FAILURE() << "stderr has byte " << static_cast<int>(u) << "\n" << explain(arguments, r);
      return;
    }
  }
}

// Exit 2, the usage and a last line "proxfusion COMMAND: <reason containing `reason`>".
void expect_usage_error(const std::string& arguments, const std::string& reason) {
  const Result r = run(arguments);
  EXPECT_EQ(r.status, 2) << explain(arguments, r);
  EXPECT_NE(r.err.find("usage: proxfusion "), std::string::npos) << explain(arguments, r);
  const size_t last = r.err.rfind('\n', r.err.size() >= 2 ? r.err.size() - 2 : 0);
  const std::string line = r.err.substr(last == std::string::npos ? 0 : last + 1);
  EXPECT_EQ(line.rfind("proxfusion ", 0), 0u) << explain(arguments, r);
  EXPECT_NE(line.find(reason), std::string::npos) << "expected reason '" << reason << "'\n" << explain(arguments, r);
  expect_printable(arguments, r);
}

// Exit 1 and a message naming `file` and saying `reason`, no usage.
void expect_file_error(const std::string& arguments, const std::string& file, const std::string& reason) {
  const Result r = run(arguments);
  EXPECT_EQ(r.status, 1) << explain(arguments, r);
  EXPECT_NE(r.err.find(file), std::string::npos) << "expected the file named\n" << explain(arguments, r);
  EXPECT_NE(r.err.find(reason), std::string::npos) << "expected reason '" << reason << "'\n" << explain(arguments, r);
  EXPECT_EQ(r.err.find("usage:"), std::string::npos) << explain(arguments, r);
  expect_printable(arguments, r);
}

const Files& f() { return Files::get(); }

TEST(Main, NoCommandOrAnUnknownOneIsAUsageError) {
  const Result none = run("");
  EXPECT_EQ(none.status, 2);
  EXPECT_NE(none.err.find("missing COMMAND"), std::string::npos) << none.err;
  const Result unknown = run("segmnet x.pcd");
  EXPECT_EQ(unknown.status, 2);
  EXPECT_NE(unknown.err.find("unknown command 'segmnet'"), std::string::npos) << unknown.err;
  const Result help = run("--help");
  EXPECT_EQ(help.status, 0);
  EXPECT_NE(help.out.find("commands:"), std::string::npos);
  EXPECT_EQ(run("help no-such-command").status, 2);
}

TEST(Segment, RejectsBadCloudsAndArguments) {
  expect_help("segment");
  expect_usage_error("segment", "missing CLOUD.pcd");
  expect_usage_error("segment a.pcd b.pcd", "'b.pcd'");
  expect_usage_error("segment " + f().empty + " --colour", "unknown option --colour");
  expect_usage_error("segment " + f().empty + " --config", "--config needs a value");
  expect_file_error("segment " + f().missing, f().missing, "No such file");
  expect_file_error("segment " + f().empty, f().empty, "empty");
  expect_file_error("segment " + f().photo, f().photo, "not a PCD file");
  expect_file_error("segment " + f().truncated_pcd, f().truncated_pcd, "truncated");
  expect_file_error("segment " + f().truncated_binary_pcd, f().truncated_binary_pcd, "truncated");
  expect_file_error("segment " + f().truncated_ascii_pcd, f().truncated_ascii_pcd, "truncated");
  expect_file_error("segment " + f().header_after_data_pcd, f().header_after_data_pcd, "after DATA");
  expect_file_error("segment " + f().blank_header_line_pcd, f().blank_header_line_pcd, "starts with a blank");
  expect_file_error("segment " + f().dir, f().dir, "not a regular file");
  expect_file_error("segment " + f().tiny_pcd + " --config " + f().photo, f().photo, "");
  expect_file_error("segment " + f().tiny_pcd + " --config " + f().wrong_field_textproto, f().wrong_field_textproto,
                    "no_such_field");
  expect_file_error("segment " + f().tiny_pcd + " --models " + f().garbage_pb, f().garbage_pb, "not a model library");
  expect_file_error("segment " + f().tiny_pcd + " --models " + f().empty, f().empty, "");
  // A valid cloud with no table in it: "found nothing", not a failure.
  const Result tiny = run("segment " + f().tiny_pcd + " --no-recognition");
  EXPECT_EQ(tiny.status, 3) << explain("segment tiny", tiny);
}

TEST(Recognize, RejectsBadCloudsAndArguments) {
  const std::string scene = kData + "/pcl/milk_cartoon_all_small_clorox.pcd";
  const std::string model = kData + "/pcl/milk.pcd";
  expect_help("recognize");
  expect_usage_error("recognize", "--model MODEL.pcd is required");
  expect_usage_error("recognize --model " + model, "--scene SCENE.pcd is required");
  expect_usage_error("recognize --model " + model + " --scene " + scene + " extra", "'extra'");
  expect_usage_error("recognize --model " + model + " --scene " + scene + " --scene-spacing 0", "--scene-spacing");
  expect_usage_error("recognize --model " + model + " --scene " + scene + " --scene-spacing abc",
                     "--scene-spacing needs a number (got 'abc')");
  expect_usage_error("recognize --model " + model + " --scene " + scene + " --min-confidence 2", "[0, 1]");
  expect_usage_error("recognize --model " + model + " --scene " + scene + " --min-confidence nan", "needs a number");
  expect_file_error("recognize --model " + f().photo + " --scene " + f().truncated_pcd, f().photo, "not a PCD file");
  expect_file_error("recognize --model " + f().empty + " --scene " + f().empty, f().empty, "empty");
  expect_file_error("recognize --model " + model + " --scene " + f().truncated_pcd, f().truncated_pcd, "truncated");
  expect_file_error("recognize --model " + f().missing + " --scene " + scene, f().missing, "No such file");
  expect_file_error("recognize --model " + model + " --scene " + f().truncated_binary_pcd, f().truncated_binary_pcd,
                    "truncated");
  expect_file_error("recognize --model " + model + " --scene " + scene + " --config " + f().truncated_textproto,
                    f().truncated_textproto, "");
  // Three points: no model to build, no scene to search; neither crashes.
  const Result tiny_model = run("recognize --model " + f().tiny_pcd + " --scene " + f().tiny_pcd);
  EXPECT_TRUE(tiny_model.status == 1 || tiny_model.status == 3) << explain("recognize tiny", tiny_model);
}

TEST(DetectTags, RejectsBadImagesAndArguments) {
  const std::string photo = kData + "/apriltag/34085369442_304b6bafd9_c.jpg";
  expect_help("detect-tags");
  expect_usage_error("detect-tags", "missing IMAGE");
  expect_usage_error("detect-tags " + photo + " --quad-decimate 0", "--quad-decimate must be in");
  expect_usage_error("detect-tags " + photo + " --quad-decimate 1,5", "needs a number");
  expect_usage_error("detect-tags " + photo + " --threads 0", "--threads");
  expect_usage_error("detect-tags " + photo + " --threads 2.5", "needs an integer");
  expect_usage_error("detect-tags " + photo + " --tag-size -0.06", "--tag-size");
  expect_usage_error("detect-tags " + photo + " --fx 500", "go together");
  expect_usage_error("detect-tags " + photo + " --fx 500 --fy 500 --cx 320 --cy x", "--cy needs a number");
  expect_usage_error("detect-tags " + photo + " --family tag99h1", "unknown tag family");
  expect_usage_error("detect-tags " + photo + " --camera-info " + f().truncated_json + " --fx 1 --fy 1 --cx 1 --cy 1",
                     "not both");
  expect_file_error("detect-tags " + f().missing, f().missing, "No such file");
  expect_file_error("detect-tags " + f().empty, f().empty, "cannot read as an image");
  expect_file_error("detect-tags " + f().truncated_photo, f().truncated_photo, "cannot read as an image");
  expect_file_error("detect-tags " + f().cloud_as_image, f().cloud_as_image, "cannot read as an image");
  expect_file_error("detect-tags " + photo + " --camera-info " + f().truncated_json, f().truncated_json, "");
  expect_file_error("detect-tags " + photo + " --camera-info " + f().empty, f().empty, "");
  expect_file_error("detect-tags " + photo + " --camera-info " + f().photo, f().photo, "");
  expect_file_error("detect-tags " + photo + " --camera-info " + f().missing, f().missing, "No such file");
}

TEST(FingerCalibrate, RejectsBadSamplesAndArguments) {
  const std::string out = f().dir + "/calibration.textproto";
  expect_help("finger-calibrate");
  expect_usage_error("finger-calibrate --out " + out, "missing SAMPLES");
  expect_usage_error("finger-calibrate " + f().truncated_csv, "--out FILE is required");
  expect_usage_error("finger-calibrate " + f().truncated_csv + " --out " + out + " --noise-floor-sigmas x",
                     "--noise-floor-sigmas needs a number");
  expect_usage_error("finger-calibrate " + f().truncated_csv + " --out " + out + " --min-noise-floor -3",
                     "--min-noise-floor must be in");
  expect_file_error("finger-calibrate " + f().missing + " --out " + out, f().missing, "No such file");
  expect_file_error("finger-calibrate " + f().empty + " --out " + out, f().empty, "");
  expect_file_error("finger-calibrate " + f().truncated_csv + " --out " + out, f().truncated_csv, "");
  expect_file_error("finger-calibrate " + f().photo + " --out " + out, f().photo, "");
  std::ifstream written(out);
  EXPECT_FALSE(written.good()) << "nothing is written from a bad samples file";
}

TEST(SimFingerSamples, RejectsBadScenesAndArguments) {
  const std::string out = f().dir + "/samples.csv";
  expect_help("sim-finger-samples");
  expect_usage_error("sim-finger-samples", "--out FILE is required");
  expect_usage_error("sim-finger-samples --out " + out + " --step 0", "--step must be in");
  expect_usage_error("sim-finger-samples --out " + out + " --repeats many", "--repeats needs an integer");
  expect_usage_error("sim-finger-samples --out " + out + " --max-distance inf", "needs a number");
  expect_usage_error("sim-finger-samples --out " + out + " positional", "'positional'");
  expect_file_error("sim-finger-samples --out " + out + " --scene " + f().missing, f().missing, "No such file");
  expect_file_error("sim-finger-samples --out " + out + " --scene " + f().truncated_textproto, f().truncated_textproto,
                    "");
  expect_file_error("sim-finger-samples --out " + out + " --scene " + f().photo, f().photo, "");
  expect_file_error("sim-finger-samples --out " + out + " --scene " + f().empty, f().empty, "");
  expect_file_error("sim-finger-samples --out " + f().missing + "/x.csv --repeats 1 --base 0 --max-distance 0.0025",
                    f().missing + "/x.csv", "cannot write");
}

TEST(SimRender, RejectsBadScenesAndArguments) {
  const std::string out = f().dir + "/render";
  expect_help("sim-render");
  expect_usage_error("sim-render cubes", "--out DIR is required");
  expect_usage_error("sim-render --out " + out, "missing SCENE");
  expect_usage_error("sim-render cubes --out " + out + " --seed -1", "--seed must be");
  expect_usage_error("sim-render cubes --out " + out + " --tool 0.5,0,0.3", "--tool takes 4");
  expect_usage_error("sim-render cubes --out " + out + " --tool 0.5,0,x,0", "--tool needs a number");
  expect_usage_error("sim-render cubes --out " + out + " --width 2", "--width must be in");
  expect_file_error("sim-render no_such_scene --out " + out, "no_such_scene", "no scene file");
  expect_file_error("sim-render " + f().missing + " --out " + out, f().missing, "No such file");
  expect_file_error("sim-render " + f().empty + " --out " + out, f().empty, "");
  expect_file_error("sim-render " + f().truncated_textproto + " --out " + out, f().truncated_textproto, "");
  expect_file_error("sim-render " + f().photo + " --out " + out, f().photo, "");
  expect_file_error("sim-render " + f().wrong_field_textproto + " --out " + out, f().wrong_field_textproto,
                    "no_such_field");
}

TEST(BuildModels, RejectsBadRecipesAndArguments) {
  const std::string out = f().dir + "/models.pb";
  expect_help("build-models");
  expect_usage_error("build-models extra", "'extra'");
  expect_usage_error("build-models --out", "--out needs a value");
  expect_file_error("build-models --out " + out + " --spec " + f().missing, f().missing, "");
  expect_file_error("build-models --out " + out + " --spec " + f().truncated_textproto, f().truncated_textproto, "");
  expect_file_error("build-models --out " + out + " --spec " + f().photo, f().photo, "");
  expect_file_error("build-models --out " + out + " --spec " + f().wrong_field_textproto, f().wrong_field_textproto,
                    "no_such_field");
  expect_file_error("build-models --out " + out + " --spec " + f().empty, f().empty, "");
  expect_file_error("build-models --out " + out + " --data-dir " + f().missing, f().missing, "");
}

TEST(ShmClean, RejectsBadArguments) {
  expect_help("shm-clean");
  expect_usage_error("shm-clean --port", "unknown option --port");
  expect_usage_error("shm-clean /dev/shm", "'/dev/shm'");
  expect_file_error("shm-clean --dir " + f().missing, f().missing, "not a directory");
  expect_file_error("shm-clean --dir " + f().photo, f().photo, "not a directory");
}

// The DDS commands: their files are --profiles; wrong numbers are caught before DDS starts.
void expect_dds_options_checked(const std::string& command) {
  expect_usage_error(command + " --domain abc", "--domain needs an integer");
  expect_usage_error(command + " --domain 300", "--domain must be an integer in [0, 232]");
  expect_usage_error(command + " --domain", "--domain needs a value");
  expect_usage_error(command + " --profile ''", "--profile");
  expect_file_error(command + " --profiles " + f().missing, f().missing, "No such file");
  expect_file_error(command + " --profiles " + f().dir, f().dir, "is a directory");
}

TEST(Topics, RejectsBadArguments) {
  expect_help("topics");
  expect_usage_error("topics --wait -1", "--wait must be in");
  expect_usage_error("topics --wait soon", "--wait needs a number");
  expect_usage_error("topics extra", "'extra'");
  expect_dds_options_checked("topics");
}

TEST(Echo, RejectsBadArguments) {
  expect_help("echo");
  expect_usage_error("echo", "missing TOPIC");
  expect_usage_error("echo rt/a rt/b", "'rt/b'");
  expect_usage_error("echo rt/a --count -1", "--count must be");
  expect_usage_error("echo rt/a --count 1e3", "--count needs an integer");
  expect_usage_error("echo rt/a --timeout 1e30", "--timeout must be in");
  expect_usage_error("echo rt/a --max-items x", "--max-items needs an integer");
  expect_dds_options_checked("echo rt/a");
}

TEST(Health, RejectsBadArguments) {
  expect_help("health");
  expect_usage_error("health", "missing SERVICE");
  expect_usage_error("health perception --timeout nan", "--timeout needs a number");
  expect_usage_error("health perception --instance", "--instance needs a value");
  expect_dds_options_checked("health perception");
}

// The launcher is not a `proxfusion` command but takes arguments and a file from users too.
TEST(Launch, RejectsBadArgumentsAndSystemFiles) {
  const Result help = run_program("proxfusion-launch", "--help");
  EXPECT_EQ(help.status, 0) << help.err;
  EXPECT_EQ(help.out.rfind("usage: proxfusion-launch", 0), 0u) << help.out;
  const std::string system = kSource + "/deploy/launch/scene_calibration.textproto";
  for (const char* domain : {"7x", "-1", "233", "", "1e2"}) {
    const Result r = run_program("proxfusion-launch", system + " --domain '" + domain + "'");
    EXPECT_EQ(r.status, 2) << "--domain '" << domain << "': " << r.err;
    EXPECT_NE(r.err.find("--domain needs a DDS domain id from 0 to 232"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("usage: proxfusion-launch"), std::string::npos) << r.err;
  }
  const Result no_value = run_program("proxfusion-launch", system + " --log-dir");
  EXPECT_EQ(no_value.status, 2);
  EXPECT_NE(no_value.err.find("--log-dir needs a value"), std::string::npos) << no_value.err;
  const Result none = run_program("proxfusion-launch", "");
  EXPECT_EQ(none.status, 2);
  EXPECT_NE(none.err.find("missing SYSTEM.textproto"), std::string::npos) << none.err;
  // Missing, empty (it parses: every field has a default, but it names no service), truncated,
  // a photo: exit 1 naming the file, before any service starts.
  const std::string empty_system = f().dir + "/empty_system.textproto";
  write_file(empty_system, "");
  for (const std::string& file : {f().missing, empty_system, f().truncated_textproto, f().photo}) {
    const Result r = run_program("proxfusion-launch", file + " --domain 199");
    EXPECT_EQ(r.status, 1) << file << ": " << r.err;
    EXPECT_NE(r.err.find(file), std::string::npos) << r.err;
  }
}

TEST(Arm, RejectsBadArguments) {
  expect_help("arm");
  expect_usage_error("arm", "missing X,Y,Z,YAW");
  expect_usage_error("arm 0.5,0,0.3", "X,Y,Z,YAW takes 4");
  expect_usage_error("arm 0.5,0,0.3,", "X,Y,Z,YAW needs a number");
  expect_usage_error("arm 0.5,0,zero,0", "X,Y,Z,YAW needs a number (got 'zero')");
  expect_usage_error("arm 500,0,0.3,0", "metres");
  expect_usage_error("arm 0.5,0,0.3,0 --speed 0", "--speed must be in");
  expect_usage_error("arm 0.5,0,0.3,0 --timeout x", "--timeout needs a number");
  expect_dds_options_checked("arm 0.5,0,0.3,0");
}

}  // namespace
