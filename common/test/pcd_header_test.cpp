// The PCD check that runs before PCL reads a file: every way a file can lie about its contents
// is an error naming the file, never an out-of-bounds read.
#include "proxfusion/common/pcd_header.h"

#include <gtest/gtest.h>

#include <fstream>
#include <stdexcept>

namespace proxfusion {
namespace {

const std::string kHeader =
    "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS x y z rgb\nSIZE 4 4 4 4\nTYPE F F F U\n"
    "COUNT 1 1 1 1\nWIDTH 2\nHEIGHT 1\nVIEWPOINT 0.1 0 0 1 0 0 0\nPOINTS 2\n";

std::string error_of(const std::string& bytes) {
  try {
    check_pcd_bytes(bytes, "cloud.pcd");
  } catch (const std::runtime_error& error) {
    return error.what();
  }
  return {};
}

TEST(PcdHeader, ReadsAValidBinaryHeader) {
  const std::string file = kHeader + "DATA binary\n" + std::string(32, '\0');
  const PcdHeader header = check_pcd_bytes(file, "cloud.pcd");
  EXPECT_EQ(header.fields, (std::vector<std::string>{"x", "y", "z", "rgb"}));
  EXPECT_EQ(header.width, 2u);
  EXPECT_EQ(header.height, 1u);
  EXPECT_EQ(header.point_step, 16u);
  EXPECT_EQ(header.data, "binary");
  EXPECT_EQ(header.data_offset, file.size() - 32);
  EXPECT_DOUBLE_EQ(header.viewpoint[0], 0.1);
}

TEST(PcdHeader, AcceptsAsciiWithCrLfAndAnEmptyCloud) {
  EXPECT_EQ(error_of(kHeader + "DATA ascii\r\n1 2 3 0\r\n4 5 6 0\r\n"), "");
  EXPECT_EQ(error_of("FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 0\nHEIGHT 0\nPOINTS 0\nDATA binary\n"), "");
}

TEST(PcdHeader, RejectsAnEmptyFile) {
  EXPECT_NE(error_of("").find("cloud.pcd': the file is empty"), std::string::npos);
}

TEST(PcdHeader, RejectsBytesThatAreNotAPcdFile) {
  EXPECT_NE(error_of(std::string("\x89PNG\r\n\x1a\n\0\0\0\rIHDR", 16)).find("line 1 of the header is not text"),
            std::string::npos);
  EXPECT_NE(error_of("hello world\n").find("'hello' on line 1 is not a PCD header keyword"), std::string::npos);
  EXPECT_NE(error_of("# only a comment\n").find("ends before its DATA line"), std::string::npos);
}

TEST(PcdHeader, RejectsInconsistentFields) {
  EXPECT_NE(error_of("FIELDS x y z\nSIZE 4 4\nTYPE F F F\nPOINTS 0\nDATA ascii\n").find("2 values for 3 fields"),
            std::string::npos);
  EXPECT_NE(error_of("SIZE 4\n").find("before FIELDS"), std::string::npos);
  EXPECT_NE(error_of("FIELDS x\nSIZE 3\nTYPE F\nPOINTS 0\nDATA ascii\n").find("size '3'"), std::string::npos);
  EXPECT_NE(error_of("FIELDS x\nSIZE 2\nTYPE F\nPOINTS 0\nDATA ascii\n").find("float of 2 bytes"), std::string::npos);
  EXPECT_NE(error_of("FIELDS x\nSIZE 4\nTYPE Q\nPOINTS 0\nDATA ascii\n").find("type 'Q'"), std::string::npos);
  EXPECT_NE(error_of("FIELDS x\nSIZE 4\nTYPE F\nCOUNT 0\nPOINTS 0\nDATA ascii\n").find("count '0'"), std::string::npos);
  EXPECT_NE(error_of("FIELDS x\nSIZE 4\nTYPE F\nWIDTH 3\nHEIGHT 2\nPOINTS 5\nDATA ascii\n").find("is not POINTS"),
            std::string::npos);
  EXPECT_NE(error_of("FIELDS x\nSIZE 4\nTYPE F\nPOINTS -1\nDATA ascii\n").find("non-negative integer"),
            std::string::npos);
  EXPECT_NE(error_of("FIELDS x\nSIZE 4\nTYPE F\nPOINTS 1\nDATA lzma\n").find("ascii, binary or binary_compressed"),
            std::string::npos);
}

TEST(PcdHeader, RejectsTruncatedData) {
  EXPECT_NE(error_of(kHeader + "DATA binary\n" + std::string(31, '\0')).find("truncated: 2 points need 32 bytes"),
            std::string::npos);
  EXPECT_NE(error_of(kHeader + "DATA ascii\n1 2 3 0\n").find("truncated: 2 points announced, 1 lines"),
            std::string::npos);
  EXPECT_NE(error_of(kHeader + "DATA binary_compressed\n\x05\0\0").find("no compressed block"), std::string::npos);
  // Sizes of the compressed block: 10 bytes compressed, 32 uncompressed, but only 4 present.
  EXPECT_NE(error_of(kHeader + "DATA binary_compressed\n" + std::string("\x0a\0\0\0\x20\0\0\0abcd", 12))
                .find("truncated: the compressed block is 10 bytes"),
            std::string::npos);
  EXPECT_NE(
      error_of(kHeader + "DATA binary_compressed\n" + std::string("\x04\0\0\0\x21\0\0\0abcd", 12)).find("corrupt"),
      std::string::npos);
}

// Found by tools/fuzz.sh pcd: PCL reads header keywords past DATA, and an empty FIELDS there made
// it read out of bounds (SEGV in pcl::PCDReader::read).
TEST(PcdHeader, RejectsHeaderKeywordsAfterData) {
  EXPECT_NE(error_of(kHeader + "DATA ascii\nVERSION\nFIELDS\n")
                .find("line 12, after DATA, starts with the header "
                      "keyword VERSION"),
            std::string::npos)
      << error_of(kHeader + "DATA ascii\nVERSION\nFIELDS\n");
  EXPECT_NE(error_of(kHeader + "DATA ascii\n\n# a comment\nFIELDSx\n1 2 3 0\n").find("keyword FIELDS"),
            std::string::npos);
  EXPECT_NE(error_of(kHeader + "DATA binary\nDATA" + std::string(28, '\0')).find("keyword DATA"), std::string::npos);
  // Numbers after DATA are points, whatever follows them.
  EXPECT_EQ(error_of(kHeader + "DATA ascii\n1 2 3 0\nFIELDS\n"), "");
}

// Found by tools/fuzz.sh pcd: PCL ends the header at a line whose first word is empty, so a
// header line that starts with a blank left it with no fields (SEGV in pcl::PCDReader::read).
TEST(PcdHeader, RejectsAHeaderLineThatStartsWithABlank) {
  const std::string fields = "FIELDS x y z rgb\nSIZE 4 4 4 4\nTYPE F F F U\nPOINTS 1\nDATA ascii\n1 2 3 4\n";
  EXPECT_NE(error_of(" \n" + fields).find("line 1 of the header starts with a blank"), std::string::npos);
  EXPECT_NE(error_of("\r\n" + fields).find("line 1 of the header starts with a blank"), std::string::npos);
  EXPECT_NE(error_of("VERSION 0.7\n  # an indented comment\n" + fields).find("line 2 of the header"),
            std::string::npos);
  EXPECT_EQ(error_of("\n\n" + fields), "") << "empty lines are skipped, by PCL too";
}

TEST(PcdHeader, RejectsAHeaderAnnouncingMoreDataThanItCouldHold) {
  EXPECT_NE(error_of("FIELDS x\nSIZE 8\nTYPE F\nCOUNT 65536\nWIDTH 4294967295\nHEIGHT 1\nDATA binary\n")
                .find("bytes of points"),
            std::string::npos);
}

TEST(PcdHeader, FileErrorsNameTheFile) {
  try {
    check_pcd_file("/nonexistent/cloud.pcd");
    FAIL();
  } catch (const std::runtime_error& error) {
    EXPECT_NE(std::string(error.what()).find("'/nonexistent/cloud.pcd': No such file"), std::string::npos)
        << error.what();
  }
  EXPECT_THROW(check_pcd_file("/tmp"), std::runtime_error);
}

}  // namespace
}  // namespace proxfusion
