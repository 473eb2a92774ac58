<?xml version="1.0" encoding="UTF-8"?>

<net version="1.20" junctionCornerDetail="5" limitTurnSpeed="5.50" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/net_file.xsd">

    <location netOffset="0.00,0.00" convBoundary="-210.00,-210.00,210.00,210.00" origBoundary="-210.00,-210.00,210.00,210.00" projParameter="!"/>

    <edge id=":rE_0" function="internal">
        <lane id=":rE_0_0" index="0" speed="6.94" length="8.35" shape="36.59,1.60 34.57,1.92 32.93,2.87 31.68,4.45 30.81,6.67"/>
    </edge>
    <edge id=":rE_1" function="internal">
        <lane id=":rE_1_0" index="0" speed="6.94" length="8.35" shape="30.81,-6.67 31.68,-4.45 32.93,-2.87 34.57,-1.92 36.59,-1.60"/>
    </edge>
    <edge id=":rE_2" function="internal">
        <lane id=":rE_2_0" index="0" speed="8.33" length="13.51" shape="30.81,-6.67 31.53,-3.23 31.77,-0.00 31.53,3.23 30.81,6.67"/>
    </edge>
    <edge id=":rN_0" function="internal">
        <lane id=":rN_0_0" index="0" speed="6.94" length="8.35" shape="-1.60,36.59 -1.92,34.57 -2.87,32.93 -4.45,31.68 -6.67,30.81"/>
    </edge>
    <edge id=":rN_1" function="internal">
        <lane id=":rN_1_0" index="0" speed="6.94" length="8.35" shape="6.67,30.81 4.45,31.68 2.87,32.93 1.92,34.57 1.60,36.59"/>
    </edge>
    <edge id=":rN_2" function="internal">
        <lane id=":rN_2_0" index="0" speed="8.33" length="13.51" shape="6.67,30.81 3.23,31.53 0.00,31.77 -3.23,31.53 -6.67,30.81"/>
    </edge>
    <edge id=":rS_0" function="internal">
        <lane id=":rS_0_0" index="0" speed="6.94" length="8.35" shape="1.60,-36.59 1.92,-34.57 2.87,-32.93 4.45,-31.68 6.67,-30.81"/>
    </edge>
    <edge id=":rS_1" function="internal">
        <lane id=":rS_1_0" index="0" speed="6.94" length="8.35" shape="-6.67,-30.81 -4.45,-31.68 -2.87,-32.93 -1.92,-34.57 -1.60,-36.59"/>
    </edge>
    <edge id=":rS_2" function="internal">
        <lane id=":rS_2_0" index="0" speed="8.33" length="13.51" shape="-6.67,-30.81 -3.23,-31.53 -0.00,-31.77 3.23,-31.53 6.67,-30.81"/>
    </edge>
    <edge id=":rW_0" function="internal">
        <lane id=":rW_0_0" index="0" speed="6.94" length="8.35" shape="-30.81,6.67 -31.68,4.45 -32.93,2.87 -34.57,1.92 -36.59,1.60"/>
    </edge>
    <edge id=":rW_1" function="internal">
        <lane id=":rW_1_0" index="0" speed="8.33" length="13.51" shape="-30.81,6.67 -31.53,3.23 -31.77,0.00 -31.53,-3.23 -30.81,-6.67"/>
    </edge>
    <edge id=":rW_2" function="internal">
        <lane id=":rW_2_0" index="0" speed="6.94" length="8.35" shape="-36.59,-1.60 -34.57,-1.92 -32.93,-2.87 -31.68,-4.45 -30.81,-6.67"/>
    </edge>

    <edge id="in_E" from="oE" to="rE" priority="1">
        <lane id="in_E_0" index="0" speed="13.89" length="173.41" shape="210.00,1.60 36.59,1.60"/>
    </edge>
    <edge id="in_N" from="oN" to="rN" priority="1">
        <lane id="in_N_0" index="0" speed="13.89" length="173.41" shape="-1.60,210.00 -1.60,36.59"/>
    </edge>
    <edge id="in_S" from="oS" to="rS" priority="1">
        <lane id="in_S_0" index="0" speed="13.89" length="173.41" shape="1.60,-210.00 1.60,-36.59"/>
    </edge>
    <edge id="in_W" from="oW" to="rW" priority="1">
        <lane id="in_W_0" index="0" speed="13.89" length="173.41" shape="-210.00,-1.60 -36.59,-1.60"/>
    </edge>
    <edge id="out_E" from="rE" to="oE" priority="1">
        <lane id="out_E_0" index="0" speed="13.89" length="173.41" shape="36.59,-1.60 210.00,-1.60"/>
    </edge>
    <edge id="out_N" from="rN" to="oN" priority="1">
        <lane id="out_N_0" index="0" speed="13.89" length="173.41" shape="1.60,36.59 1.60,210.00"/>
    </edge>
    <edge id="out_S" from="rS" to="oS" priority="1">
        <lane id="out_S_0" index="0" speed="13.89" length="173.41" shape="-1.60,-36.59 -1.60,-210.00"/>
    </edge>
    <edge id="out_W" from="rW" to="oW" priority="1">
        <lane id="out_W_0" index="0" speed="13.89" length="173.41" shape="-36.59,1.60 -210.00,1.60"/>
    </edge>
    <edge id="ring_EN" from="rE" to="rN" priority="2" shape="30.00,0.00 29.54,5.21 28.19,10.26 25.98,15.00 22.98,19.28 19.28,22.98 15.00,25.98 10.26,28.19 5.21,29.54 0.00,30.00">
        <lane id="ring_EN_0" index="0" speed="8.33" length="36.11" shape="30.81,6.67 29.70,10.81 27.37,15.80 24.21,20.31 20.31,24.21 15.80,27.37 10.81,29.70 6.67,30.81"/>
    </edge>
    <edge id="ring_NW" from="rN" to="rW" priority="2" shape="0.00,30.00 -5.21,29.54 -10.26,28.19 -15.00,25.98 -19.28,22.98 -22.98,19.28 -25.98,15.00 -28.19,10.26 -29.54,5.21 -30.00,0.00">
        <lane id="ring_NW_0" index="0" speed="8.33" length="36.11" shape="-6.67,30.81 -10.81,29.70 -15.80,27.37 -20.31,24.21 -24.21,20.31 -27.37,15.80 -29.70,10.81 -30.81,6.67"/>
    </edge>
    <edge id="ring_SE" from="rS" to="rE" priority="2" shape="0.00,-30.00 5.21,-29.54 10.26,-28.19 15.00,-25.98 19.28,-22.98 22.98,-19.28 25.98,-15.00 28.19,-10.26 29.54,-5.21 30.00,0.00">
        <lane id="ring_SE_0" index="0" speed="8.33" length="36.11" shape="6.67,-30.81 10.81,-29.70 15.80,-27.37 20.31,-24.21 24.21,-20.31 27.37,-15.80 29.70,-10.81 30.81,-6.67"/>
    </edge>
    <edge id="ring_WS" from="rW" to="rS" priority="2" shape="-30.00,0.00 -29.54,-5.21 -28.19,-10.26 -25.98,-15.00 -22.98,-19.28 -19.28,-22.98 -15.00,-25.98 -10.26,-28.19 -5.21,-29.54 0.00,-30.00">
        <lane id="ring_WS_0" index="0" speed="8.33" length="36.11" shape="-30.81,-6.67 -29.70,-10.81 -27.37,-15.80 -24.21,-20.31 -20.31,-24.21 -15.80,-27.37 -10.81,-29.70 -6.67,-30.81"/>
    </edge>

    <junction id="oE" type="dead_end" x="210.00" y="0.00" incLanes="out_E_0" intLanes="" shape="210.00,0.00 210.00,-3.20 210.00,0.00"/>
    <junction id="oN" type="dead_end" x="0.00" y="210.00" incLanes="out_N_0" intLanes="" shape="0.00,210.00 3.20,210.00 0.00,210.00"/>
    <junction id="oS" type="dead_end" x="0.00" y="-210.00" incLanes="out_S_0" intLanes="" shape="0.00,-210.00 -3.20,-210.00 0.00,-210.00"/>
    <junction id="oW" type="dead_end" x="-210.00" y="0.00" incLanes="out_W_0" intLanes="" shape="-210.00,0.00 -210.00,3.20 -210.00,0.00"/>
    <junction id="rE" type="priority" x="30.00" y="0.00" incLanes="in_E_0 ring_SE_0" intLanes=":rE_0_0 :rE_1_0 :rE_2_0" shape="36.59,3.20 36.59,-3.20 34.71,-3.60 33.95,-4.10 33.32,-4.81 32.81,-5.71 32.42,-6.82 29.19,-6.53 29.89,-3.81 30.31,-1.74 30.45,0.00 30.31,1.74 29.89,3.81 29.19,6.53 32.42,6.82 33.32,4.81 33.95,4.10 34.71,3.60 35.59,3.30">
        <request index="0" response="100" foes="100" cont="0"/>
        <request index="1" response="000" foes="000" cont="0"/>
        <request index="2" response="000" foes="001" cont="0"/>
    </junction>
    <junction id="rN" type="priority" x="0.00" y="30.00" incLanes="in_N_0 ring_EN_0" intLanes=":rN_0_0 :rN_1_0 :rN_2_0" shape="-3.20,36.59 3.20,36.59 3.60,34.71 4.10,33.95 4.81,33.32 5.71,32.81 6.82,32.42 6.53,29.19 3.81,29.89 1.74,30.31 -0.00,30.45 -1.74,30.31 -3.81,29.89 -6.53,29.19 -6.82,32.42 -4.81,33.32 -4.10,33.95 -3.60,34.71 -3.30,35.59">
        <request index="0" response="100" foes="100" cont="0"/>
        <request index="1" response="000" foes="000" cont="0"/>
        <request index="2" response="000" foes="001" cont="0"/>
    </junction>
    <junction id="rS" type="priority" x="0.00" y="-30.00" incLanes="in_S_0 ring_WS_0" intLanes=":rS_0_0 :rS_1_0 :rS_2_0" shape="6.53,-29.19 6.82,-32.42 4.81,-33.32 4.10,-33.95 3.60,-34.71 3.30,-35.59 3.20,-36.59 -3.20,-36.59 -3.60,-34.71 -4.10,-33.95 -4.81,-33.32 -5.71,-32.81 -6.82,-32.42 -6.53,-29.19 -3.81,-29.89 -1.74,-30.31 0.00,-30.45 1.74,-30.31 3.81,-29.89">
        <request index="0" response="100" foes="100" cont="0"/>
        <request index="1" response="000" foes="000" cont="0"/>
        <request index="2" response="000" foes="001" cont="0"/>
    </junction>
    <junction id="rW" type="priority" x="-30.00" y="0.00" incLanes="ring_NW_0 in_W_0" intLanes=":rW_0_0 :rW_1_0 :rW_2_0" shape="-32.42,6.82 -29.19,6.53 -29.89,3.81 -30.31,1.74 -30.45,-0.00 -30.31,-1.74 -29.89,-3.81 -29.19,-6.53 -32.42,-6.82 -33.32,-4.81 -33.95,-4.10 -34.71,-3.60 -35.59,-3.30 -36.59,-3.20 -36.59,3.20 -34.71,3.60 -33.95,4.10 -33.32,4.81 -32.81,5.71">
        <request index="0" response="000" foes="000" cont="0"/>
        <request index="1" response="000" foes="100" cont="0"/>
        <request index="2" response="010" foes="010" cont="0"/>
    </junction>

    <connection from="in_E" to="ring_EN" fromLane="0" toLane="0" via=":rE_0_0" dir="r" state="m" visibility="9.00"/>
    <connection from="in_N" to="ring_NW" fromLane="0" toLane="0" via=":rN_0_0" dir="r" state="m" visibility="9.00"/>
    <connection from="in_S" to="ring_SE" fromLane="0" toLane="0" via=":rS_0_0" dir="r" state="m" visibility="9.00"/>
    <connection from="in_W" to="ring_WS" fromLane="0" toLane="0" via=":rW_2_0" dir="r" state="m" visibility="9.00"/>
    <connection from="ring_EN" to="out_N" fromLane="0" toLane="0" via=":rN_1_0" dir="r" state="M"/>
    <connection from="ring_EN" to="ring_NW" fromLane="0" toLane="0" via=":rN_2_0" dir="s" state="M"/>
    <connection from="ring_NW" to="out_W" fromLane="0" toLane="0" via=":rW_0_0" dir="r" state="M"/>
    <connection from="ring_NW" to="ring_WS" fromLane="0" toLane="0" via=":rW_1_0" dir="s" state="M"/>
    <connection from="ring_SE" to="out_E" fromLane="0" toLane="0" via=":rE_1_0" dir="r" state="M"/>
    <connection from="ring_SE" to="ring_EN" fromLane="0" toLane="0" via=":rE_2_0" dir="s" state="M"/>
    <connection from="ring_WS" to="out_S" fromLane="0" toLane="0" via=":rS_1_0" dir="r" state="M"/>
    <connection from="ring_WS" to="ring_SE" fromLane="0" toLane="0" via=":rS_2_0" dir="s" state="M"/>

    <connection from=":rE_0" to="ring_EN" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":rE_1" to="out_E" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":rE_2" to="ring_EN" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":rN_0" to="ring_NW" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":rN_1" to="out_N" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":rN_2" to="ring_NW" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":rS_0" to="ring_SE" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":rS_1" to="out_S" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":rS_2" to="ring_SE" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":rW_0" to="out_W" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":rW_1" to="ring_WS" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":rW_2" to="ring_WS" fromLane="0" toLane="0" dir="r" state="M"/>

    <roundabout nodes="rE rN rS rW" edges="ring_EN ring_NW ring_SE ring_WS"/>

</net>
