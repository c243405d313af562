#pragma once
// The fixture of tests that start real processes: a DDS domain of the test's own (DomainLease)
// and a folder for its files, removed after a pass and kept (and named) after a failure.

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <iostream>
#include <memory>
#include <string>

#include "process.hpp"

namespace dmu::test {

class ProcessTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    name_ = std::string(info->test_suite_name()) + "." + info->name();
    lease_ = std::make_unique<DomainLease>(name_);
    domain_ = lease_->domain();
    dir_ = std::filesystem::temp_directory_path() /
           ("dmu-test-" + name_ + "-" + std::to_string(getpid()));
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override {
    if (!HasFailure())
      std::filesystem::remove_all(dir_);
    else
      std::cerr << "test files kept in " << dir_ << "\n";
  }

  std::string name_;  // Suite.Test
  std::unique_ptr<DomainLease> lease_;
  int domain_ = 0;
  std::filesystem::path dir_;
};

}  // namespace dmu::test
