# Benchmarks that need the whole DDS stack (service-level benchmarks live beside their service).
proxfusion_add_benchmark(dds_pointcloud_bench SOURCES dds_pointcloud_bench.cpp
  LINK proxfusion_dds proxfusion_launch)
