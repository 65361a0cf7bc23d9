<?xml version="1.0"?>
<package format="2">
  <name>pps_drake</name>
  <version>0.1.0</version>
  <description>Robot and scene models of pps_drake: Baxter's left arm and electric gripper (written from
    published numbers), the table, the blocks and the palm marker.</description>
  <maintainer email="dev@pps-drake.local">pps_drake developers</maintainer>
  <license>BSD-3-Clause</license>
</package>
