<?xml version="1.0" encoding="UTF-8"?>
<!-- Intersection (UI) lane use (right-hand traffic): on the major road the right lane goes straight or right, the
     left lane straight or left; the minor road's single lane goes every way (left turns onto the major road's inner
     lane). Westbound (in_E) turns right to N, eastbound (in_W) right to S. -->
<connections>
    <connection from="in_E" to="out_N" fromLane="0" toLane="0"/>
    <connection from="in_E" to="out_W" fromLane="0" toLane="0"/>
    <connection from="in_E" to="out_W" fromLane="1" toLane="1"/>
    <connection from="in_E" to="out_S" fromLane="1" toLane="0"/>
    <connection from="in_W" to="out_S" fromLane="0" toLane="0"/>
    <connection from="in_W" to="out_E" fromLane="0" toLane="0"/>
    <connection from="in_W" to="out_E" fromLane="1" toLane="1"/>
    <connection from="in_W" to="out_N" fromLane="1" toLane="0"/>
    <connection from="in_N" to="out_W" fromLane="0" toLane="0"/>
    <connection from="in_N" to="out_S" fromLane="0" toLane="0"/>
    <connection from="in_N" to="out_E" fromLane="0" toLane="1"/>
    <connection from="in_S" to="out_E" fromLane="0" toLane="0"/>
    <connection from="in_S" to="out_N" fromLane="0" toLane="0"/>
    <connection from="in_S" to="out_W" fromLane="0" toLane="1"/>
</connections>
