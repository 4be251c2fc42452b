<?xml version="1.0"?>
<!-- Planar 4R of the paper's Sec. V-B: four 0.5 m links, a 0.5 kg point mass at each link centre (zero rotational
     inertia), joints about z, motion in the vertical x/y plane, gravity along -y, base at the origin. -->
<robot name="planar4r">
  <gravity xyz="0 -9.81 0"/>
  <link name="base"/>
  <link name="link1"><inertial><origin xyz="0.25 0 0"/><mass value="0.5"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial></link>
  <link name="link2"><inertial><origin xyz="0.25 0 0"/><mass value="0.5"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial></link>
  <link name="link3"><inertial><origin xyz="0.25 0 0"/><mass value="0.5"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial></link>
  <link name="link4"><inertial><origin xyz="0.25 0 0"/><mass value="0.5"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial></link>
  <link name="ee"/>
  <joint name="joint1" type="revolute"><parent link="base"/><child link="link1"/><origin xyz="0 0 0"/><axis xyz="0 0 1"/><limit lower="-6.283185307179586" upper="6.283185307179586" effort="50" velocity="3.0"/></joint>
  <joint name="joint2" type="revolute"><parent link="link1"/><child link="link2"/><origin xyz="0.5 0 0"/><axis xyz="0 0 1"/><limit lower="-3.0543261909900767" upper="3.0543261909900767" effort="50" velocity="3.0"/></joint>
  <joint name="joint3" type="revolute"><parent link="link2"/><child link="link3"/><origin xyz="0.5 0 0"/><axis xyz="0 0 1"/><limit lower="-3.0543261909900767" upper="3.0543261909900767" effort="50" velocity="3.0"/></joint>
  <joint name="joint4" type="revolute"><parent link="link3"/><child link="link4"/><origin xyz="0.5 0 0"/><axis xyz="0 0 1"/><limit lower="-3.0543261909900767" upper="3.0543261909900767" effort="50" velocity="3.0"/></joint>
  <joint name="ee_fixed" type="fixed"><parent link="link4"/><child link="ee"/><origin xyz="0.5 0 0"/></joint>
</robot>
