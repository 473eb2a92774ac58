<?xml version="1.0" encoding="UTF-8"?>
<!-- Highway (HR) lane mapping: the ramp feeds the acceleration lane, the motorway lanes shift left by one on `merge`;
     the acceleration lane has no successor, so ramp traffic must merge before x=850 m. -->
<connections>
    <connection from="ramp" to="merge" fromLane="0" toLane="0"/>
    <connection from="up" to="merge" fromLane="0" toLane="1"/>
    <connection from="up" to="merge" fromLane="1" toLane="2"/>
    <connection from="merge" to="down" fromLane="1" toLane="0"/>
    <connection from="merge" to="down" fromLane="2" toLane="1"/>
</connections>
