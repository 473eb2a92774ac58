<?xml version="1.0" encoding="UTF-8"?>

<net version="1.20" junctionCornerDetail="5" limitTurnSpeed="5.50" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/net_file.xsd">

    <location netOffset="0.00,0.00" convBoundary="0.00,-90.00,1300.00,0.00" origBoundary="0.00,-90.00,1300.00,0.00" projParameter="!"/>

    <edge id=":h1_0" function="internal">
        <lane id=":h1_0_0" index="0" speed="27.77" length="3.17" shape="583.27,-8.17 584.21,-8.07 584.85,-8.02 585.49,-8.00 586.43,-8.00"/>
    </edge>
    <edge id=":h1_1" function="internal">
        <lane id=":h1_1_0" index="0" speed="33.33" length="3.17" shape="583.26,-4.80 586.43,-4.80"/>
        <lane id=":h1_1_1" index="1" speed="33.33" length="3.17" shape="583.26,-1.60 586.43,-1.60"/>
    </edge>
    <edge id=":h2_0" function="internal">
        <lane id=":h2_0_0" index="0" speed="33.33" length="8.00" shape="846.00,-4.80 854.00,-4.80"/>
        <lane id=":h2_0_1" index="1" speed="33.33" length="8.00" shape="846.00,-1.60 854.00,-1.60"/>
    </edge>

    <edge id="down" from="h2" to="h3" priority="3">
        <lane id="down_0" index="0" speed="33.33" length="446.00" shape="854.00,-4.80 1300.00,-4.80"/>
        <lane id="down_1" index="1" speed="33.33" length="446.00" shape="854.00,-1.60 1300.00,-1.60"/>
    </edge>
    <edge id="merge" from="h1" to="h2" priority="3">
        <lane id="merge_0" index="0" speed="33.33" length="259.57" acceleration="1" shape="586.43,-8.00 846.00,-8.00"/>
        <lane id="merge_1" index="1" speed="33.33" length="259.57" shape="586.43,-4.80 846.00,-4.80"/>
        <lane id="merge_2" index="2" speed="33.33" length="259.57" shape="586.43,-1.60 846.00,-1.60"/>
    </edge>
    <edge id="ramp" from="r0" to="h1" priority="1" shape="250.00,-90.00 400.00,-45.00 500.00,-20.00 560.00,-9.00 600.00,-4.80">
        <lane id="ramp_0" index="0" speed="22.22" length="343.61" shape="250.46,-91.53 400.42,-46.54 500.34,-21.56 560.23,-10.58 583.27,-8.17"/>
    </edge>
    <edge id="up" from="h0" to="h1" priority="3">
        <lane id="up_0" index="0" speed="33.33" length="583.26" shape="0.00,-4.80 583.26,-4.80"/>
        <lane id="up_1" index="1" speed="33.33" length="583.26" shape="0.00,-1.60 583.26,-1.60"/>
    </edge>

    <junction id="h0" type="dead_end" x="0.00" y="0.00" incLanes="" intLanes="" shape="0.00,0.00 0.00,-6.40"/>
    <junction id="h1" type="priority" x="600.00" y="0.00" incLanes="ramp_0 up_0 up_1" intLanes=":h1_0_0 :h1_1_0 :h1_1_1" shape="586.43,0.00 586.43,-9.60 585.32,-9.61 584.93,-9.62 584.54,-9.65 584.07,-9.69 583.44,-9.76 583.10,-6.57 583.26,-6.40 583.26,0.00">
        <request index="0" response="000" foes="000" cont="0"/>
        <request index="1" response="000" foes="000" cont="0"/>
        <request index="2" response="000" foes="000" cont="0"/>
    </junction>
    <junction id="h2" type="priority" x="850.00" y="0.00" incLanes="merge_0 merge_1 merge_2" intLanes=":h2_0_0 :h2_0_1" shape="854.00,0.00 854.00,-6.40 850.97,-7.23 849.03,-8.77 847.79,-9.36 846.00,-9.60 846.00,0.00">
        <request index="0" response="00" foes="00" cont="0"/>
        <request index="1" response="00" foes="00" cont="0"/>
    </junction>
    <junction id="h3" type="dead_end" x="1300.00" y="0.00" incLanes="down_0 down_1" intLanes="" shape="1300.00,-6.40 1300.00,0.00"/>
    <junction id="r0" type="dead_end" x="250.00" y="-90.00" incLanes="" intLanes="" shape="250.00,-90.00 250.92,-93.07"/>

    <connection from="merge" to="down" fromLane="1" toLane="0" via=":h2_0_0" dir="s" state="M"/>
    <connection from="merge" to="down" fromLane="2" toLane="1" via=":h2_0_1" dir="s" state="M"/>
    <connection from="ramp" to="merge" fromLane="0" toLane="0" via=":h1_0_0" dir="s" state="M"/>
    <connection from="up" to="merge" fromLane="0" toLane="1" via=":h1_1_0" dir="s" state="M"/>
    <connection from="up" to="merge" fromLane="1" toLane="2" via=":h1_1_1" dir="s" state="M"/>

    <connection from=":h1_0" to="merge" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":h1_1" to="merge" fromLane="0" toLane="1" dir="s" state="M"/>
    <connection from=":h1_1" to="merge" fromLane="1" toLane="2" dir="s" state="M"/>
    <connection from=":h2_0" to="down" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":h2_0" to="down" fromLane="1" toLane="1" dir="s" state="M"/>

</net>
