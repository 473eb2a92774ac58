<?xml version="1.0" encoding="UTF-8"?>

<net version="1.20" junctionCornerDetail="5" limitTurnSpeed="5.50" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/net_file.xsd">

    <location netOffset="0.00,0.00" convBoundary="-200.00,-200.00,200.00,200.00" origBoundary="-200.00,-200.00,200.00,200.00" projParameter="!"/>

    <edge id=":C_0" function="internal">
        <lane id=":C_0_0" index="0" speed="6.51" length="9.03" shape="-1.60,10.40 -1.95,7.95 -3.00,6.20 -4.75,5.15 -7.20,4.80"/>
    </edge>
    <edge id=":C_1" function="internal">
        <lane id=":C_1_0" index="0" speed="11.11" length="20.80" shape="-1.60,10.40 -1.60,-10.40"/>
    </edge>
    <edge id=":C_2" function="internal">
        <lane id=":C_2_0" index="0" speed="8.67" length="16.85" shape="-1.60,10.40 -1.05,5.15 0.60,1.40 3.35,-0.85 7.20,-1.60"/>
    </edge>
    <edge id=":C_3" function="internal">
        <lane id=":C_3_0" index="0" speed="6.51" length="9.03" shape="7.20,4.80 4.75,5.15 3.00,6.20 1.95,7.95 1.60,10.40"/>
    </edge>
    <edge id=":C_4" function="internal">
        <lane id=":C_4_0" index="0" speed="13.89" length="14.40" shape="7.20,4.80 -7.20,4.80"/>
        <lane id=":C_4_1" index="1" speed="13.89" length="14.40" shape="7.20,1.60 -7.20,1.60"/>
    </edge>
    <edge id=":C_6" function="internal">
        <lane id=":C_6_0" index="0" speed="8.67" length="3.71" shape="7.20,1.60 3.56,0.89"/>
    </edge>
    <edge id=":C_14" function="internal">
        <lane id=":C_14_0" index="0" speed="8.67" length="13.14" shape="3.56,0.89 3.35,0.85 0.60,-1.40 -1.05,-5.15 -1.60,-10.40"/>
    </edge>
    <edge id=":C_7" function="internal">
        <lane id=":C_7_0" index="0" speed="6.51" length="9.03" shape="1.60,-10.40 1.95,-7.95 3.00,-6.20 4.75,-5.15 7.20,-4.80"/>
    </edge>
    <edge id=":C_8" function="internal">
        <lane id=":C_8_0" index="0" speed="11.11" length="20.80" shape="1.60,-10.40 1.60,10.40"/>
    </edge>
    <edge id=":C_9" function="internal">
        <lane id=":C_9_0" index="0" speed="8.67" length="16.85" shape="1.60,-10.40 1.05,-5.15 -0.60,-1.40 -3.35,0.85 -7.20,1.60"/>
    </edge>
    <edge id=":C_10" function="internal">
        <lane id=":C_10_0" index="0" speed="6.51" length="9.03" shape="-7.20,-4.80 -4.75,-5.15 -3.00,-6.20 -1.95,-7.95 -1.60,-10.40"/>
    </edge>
    <edge id=":C_11" function="internal">
        <lane id=":C_11_0" index="0" speed="13.89" length="14.40" shape="-7.20,-4.80 7.20,-4.80"/>
        <lane id=":C_11_1" index="1" speed="13.89" length="14.40" shape="-7.20,-1.60 7.20,-1.60"/>
    </edge>
    <edge id=":C_13" function="internal">
        <lane id=":C_13_0" index="0" speed="8.67" length="3.71" shape="-7.20,-1.60 -3.56,-0.89"/>
    </edge>
    <edge id=":C_15" function="internal">
        <lane id=":C_15_0" index="0" speed="8.67" length="13.14" shape="-3.56,-0.89 -3.35,-0.85 -0.60,1.40 1.05,5.15 1.60,10.40"/>
    </edge>

    <edge id="in_E" from="nE" to="C" priority="3">
        <lane id="in_E_0" index="0" speed="13.89" length="192.80" shape="200.00,4.80 7.20,4.80"/>
        <lane id="in_E_1" index="1" speed="13.89" length="192.80" shape="200.00,1.60 7.20,1.60"/>
    </edge>
    <edge id="in_N" from="nN" to="C" priority="1">
        <lane id="in_N_0" index="0" speed="11.11" length="189.60" shape="-1.60,200.00 -1.60,10.40"/>
    </edge>
    <edge id="in_S" from="nS" to="C" priority="1">
        <lane id="in_S_0" index="0" speed="11.11" length="189.60" shape="1.60,-200.00 1.60,-10.40"/>
    </edge>
    <edge id="in_W" from="nW" to="C" priority="3">
        <lane id="in_W_0" index="0" speed="13.89" length="192.80" shape="-200.00,-4.80 -7.20,-4.80"/>
        <lane id="in_W_1" index="1" speed="13.89" length="192.80" shape="-200.00,-1.60 -7.20,-1.60"/>
    </edge>
    <edge id="out_E" from="C" to="nE" priority="3">
        <lane id="out_E_0" index="0" speed="13.89" length="192.80" shape="7.20,-4.80 200.00,-4.80"/>
        <lane id="out_E_1" index="1" speed="13.89" length="192.80" shape="7.20,-1.60 200.00,-1.60"/>
    </edge>
    <edge id="out_N" from="C" to="nN" priority="1">
        <lane id="out_N_0" index="0" speed="11.11" length="189.60" shape="1.60,10.40 1.60,200.00"/>
    </edge>
    <edge id="out_S" from="C" to="nS" priority="1">
        <lane id="out_S_0" index="0" speed="11.11" length="189.60" shape="-1.60,-10.40 -1.60,-200.00"/>
    </edge>
    <edge id="out_W" from="C" to="nW" priority="3">
        <lane id="out_W_0" index="0" speed="13.89" length="192.80" shape="-7.20,4.80 -200.00,4.80"/>
        <lane id="out_W_1" index="1" speed="13.89" length="192.80" shape="-7.20,1.60 -200.00,1.60"/>
    </edge>

    <junction id="C" type="priority" x="0.00" y="0.00" incLanes="in_N_0 in_E_0 in_E_1 in_S_0 in_W_0 in_W_1" intLanes=":C_0_0 :C_1_0 :C_2_0 :C_3_0 :C_4_0 :C_4_1 :C_14_0 :C_7_0 :C_8_0 :C_9_0 :C_10_0 :C_11_0 :C_11_1 :C_15_0" shape="-3.20,10.40 3.20,10.40 3.64,8.18 4.20,7.40 4.98,6.84 5.98,6.51 7.20,6.40 7.20,-6.40 4.98,-6.84 4.20,-7.40 3.64,-8.18 3.31,-9.18 3.20,-10.40 -3.20,-10.40 -3.64,-8.18 -4.20,-7.40 -4.98,-6.84 -5.98,-6.51 -7.20,-6.40 -7.20,6.40 -4.98,6.84 -4.20,7.40 -3.64,8.18 -3.31,9.18">
        <request index="0"  response="00000000110000" foes="00000000110000" cont="0"/>
        <request index="1"  response="11110001110000" foes="11111001110000" cont="0"/>
        <request index="2"  response="11100101110000" foes="11100101110000" cont="0"/>
        <request index="3"  response="00000000000000" foes="10000100000000" cont="0"/>
        <request index="4"  response="00000000000000" foes="10001100000111" cont="0"/>
        <request index="5"  response="00000000000000" foes="10001100000111" cont="0"/>
        <request index="6"  response="01110000000000" foes="01111100000110" cont="1"/>
        <request index="7"  response="01100000000000" foes="01100000000000" cont="0"/>
        <request index="8"  response="11100001111000" foes="11100001111100" cont="0"/>
        <request index="9"  response="11100001110010" foes="11100001110010" cont="0"/>
        <request index="10" response="00000000000000" foes="00000001000010" cont="0"/>
        <request index="11" response="00000000000000" foes="00001111000110" cont="0"/>
        <request index="12" response="00000000000000" foes="00001111000110" cont="0"/>
        <request index="13" response="00000000111000" foes="00001100111110" cont="1"/>
    </junction>
    <junction id="nE" type="dead_end" x="200.00" y="0.00" incLanes="out_E_0 out_E_1" intLanes="" shape="200.00,0.00 200.00,-6.40 200.00,0.00"/>
    <junction id="nN" type="dead_end" x="0.00" y="200.00" incLanes="out_N_0" intLanes="" shape="0.00,200.00 3.20,200.00 0.00,200.00"/>
    <junction id="nS" type="dead_end" x="0.00" y="-200.00" incLanes="out_S_0" intLanes="" shape="0.00,-200.00 -3.20,-200.00 0.00,-200.00"/>
    <junction id="nW" type="dead_end" x="-200.00" y="0.00" incLanes="out_W_0 out_W_1" intLanes="" shape="-200.00,0.00 -200.00,6.40 -200.00,0.00"/>

    <junction id=":C_14_0" type="internal" x="3.56" y="0.89" incLanes=":C_6_0 in_W_0 in_W_1" intLanes=":C_1_0 :C_2_0 :C_8_0 :C_9_0 :C_10_0 :C_11_0 :C_11_1"/>
    <junction id=":C_15_0" type="internal" x="-3.56" y="-0.89" incLanes=":C_13_0 in_E_0 in_E_1" intLanes=":C_1_0 :C_2_0 :C_3_0 :C_4_0 :C_4_1 :C_8_0 :C_9_0"/>

    <connection from="in_E" to="out_N" fromLane="0" toLane="0" via=":C_3_0" dir="r" state="M"/>
    <connection from="in_E" to="out_W" fromLane="0" toLane="0" via=":C_4_0" dir="s" state="M"/>
    <connection from="in_E" to="out_W" fromLane="1" toLane="1" via=":C_4_1" dir="s" state="M"/>
    <connection from="in_E" to="out_S" fromLane="1" toLane="0" via=":C_6_0" dir="l" state="m"/>
    <connection from="in_N" to="out_W" fromLane="0" toLane="0" via=":C_0_0" dir="r" state="m"/>
    <connection from="in_N" to="out_S" fromLane="0" toLane="0" via=":C_1_0" dir="s" state="m"/>
    <connection from="in_N" to="out_E" fromLane="0" toLane="1" via=":C_2_0" dir="l" state="m"/>
    <connection from="in_S" to="out_E" fromLane="0" toLane="0" via=":C_7_0" dir="r" state="m"/>
    <connection from="in_S" to="out_N" fromLane="0" toLane="0" via=":C_8_0" dir="s" state="m"/>
    <connection from="in_S" to="out_W" fromLane="0" toLane="1" via=":C_9_0" dir="l" state="m"/>
    <connection from="in_W" to="out_S" fromLane="0" toLane="0" via=":C_10_0" dir="r" state="M"/>
    <connection from="in_W" to="out_E" fromLane="0" toLane="0" via=":C_11_0" dir="s" state="M"/>
    <connection from="in_W" to="out_E" fromLane="1" toLane="1" via=":C_11_1" dir="s" state="M"/>
    <connection from="in_W" to="out_N" fromLane="1" toLane="0" via=":C_13_0" dir="l" state="m"/>

    <connection from=":C_0" to="out_W" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":C_1" to="out_S" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":C_2" to="out_E" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":C_3" to="out_N" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":C_4" to="out_W" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":C_4" to="out_W" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":C_6" to="out_S" fromLane="0" toLane="0" via=":C_14_0" dir="l" state="m"/>
    <connection from=":C_14" to="out_S" fromLane="0" toLane="0" dir="l" state="M"/>
    <connection from=":C_7" to="out_E" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":C_8" to="out_N" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":C_9" to="out_W" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":C_10" to="out_S" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":C_11" to="out_E" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":C_11" to="out_E" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":C_13" to="out_N" fromLane="0" toLane="0" via=":C_15_0" dir="l" state="m"/>
    <connection from=":C_15" to="out_N" fromLane="0" toLane="0" dir="l" state="M"/>

</net>
