<?xml version="1.0" encoding="UTF-8"?>

<net version="1.20" junctionCornerDetail="5" limitTurnSpeed="5.50" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/net_file.xsd">

    <location netOffset="0.00,0.00" convBoundary="-120.00,-120.00,420.00,420.00" origBoundary="-120.00,-120.00,420.00,420.00" projParameter="!"/>

    <edge id=":J00_0" function="internal">
        <lane id=":J00_0_0" index="0" speed="6.51" length="9.03" shape="-1.60,7.20 -1.95,4.75 -3.00,3.00 -4.75,1.95 -7.20,1.60"/>
    </edge>
    <edge id=":J00_1" function="internal">
        <lane id=":J00_1_0" index="0" speed="11.11" length="14.40" shape="-1.60,7.20 -1.60,-7.20"/>
    </edge>
    <edge id=":J00_2" function="internal">
        <lane id=":J00_2_0" index="0" speed="8.00" length="14.19" shape="-1.60,7.20 -1.05,3.35 0.60,0.60 3.35,-1.05 7.20,-1.60"/>
    </edge>
    <edge id=":J00_3" function="internal">
        <lane id=":J00_3_0" index="0" speed="6.51" length="9.03" shape="7.20,1.60 4.75,1.95 3.00,3.00 1.95,4.75 1.60,7.20"/>
    </edge>
    <edge id=":J00_4" function="internal">
        <lane id=":J00_4_0" index="0" speed="11.11" length="14.40" shape="7.20,1.60 -7.20,1.60"/>
    </edge>
    <edge id=":J00_5" function="internal">
        <lane id=":J00_5_0" index="0" speed="8.00" length="14.19" shape="7.20,1.60 3.35,1.05 0.60,-0.60 -1.05,-3.35 -1.60,-7.20"/>
    </edge>
    <edge id=":J00_6" function="internal">
        <lane id=":J00_6_0" index="0" speed="6.51" length="9.03" shape="1.60,-7.20 1.95,-4.75 3.00,-3.00 4.75,-1.95 7.20,-1.60"/>
    </edge>
    <edge id=":J00_7" function="internal">
        <lane id=":J00_7_0" index="0" speed="11.11" length="14.40" shape="1.60,-7.20 1.60,7.20"/>
    </edge>
    <edge id=":J00_8" function="internal">
        <lane id=":J00_8_0" index="0" speed="8.00" length="14.19" shape="1.60,-7.20 1.05,-3.35 -0.60,-0.60 -3.35,1.05 -7.20,1.60"/>
    </edge>
    <edge id=":J00_9" function="internal">
        <lane id=":J00_9_0" index="0" speed="6.51" length="9.03" shape="-7.20,-1.60 -4.75,-1.95 -3.00,-3.00 -1.95,-4.75 -1.60,-7.20"/>
    </edge>
    <edge id=":J00_10" function="internal">
        <lane id=":J00_10_0" index="0" speed="11.11" length="14.40" shape="-7.20,-1.60 7.20,-1.60"/>
    </edge>
    <edge id=":J00_11" function="internal">
        <lane id=":J00_11_0" index="0" speed="8.00" length="14.19" shape="-7.20,-1.60 -3.35,-1.05 -0.60,0.60 1.05,3.35 1.60,7.20"/>
    </edge>
    <edge id=":J01_0" function="internal">
        <lane id=":J01_0_0" index="0" speed="6.51" length="9.03" shape="-1.60,160.40 -1.95,157.95 -3.00,156.20 -4.75,155.15 -7.20,154.80"/>
    </edge>
    <edge id=":J01_1" function="internal">
        <lane id=":J01_1_0" index="0" speed="11.11" length="20.80" shape="-1.60,160.40 -1.60,139.60"/>
    </edge>
    <edge id=":J01_2" function="internal">
        <lane id=":J01_2_0" index="0" speed="8.67" length="16.85" shape="-1.60,160.40 -1.05,155.15 0.60,151.40 3.35,149.15 7.20,148.40"/>
    </edge>
    <edge id=":J01_3" function="internal">
        <lane id=":J01_3_0" index="0" speed="6.51" length="9.03" shape="7.20,154.80 4.75,155.15 3.00,156.20 1.95,157.95 1.60,160.40"/>
    </edge>
    <edge id=":J01_4" function="internal">
        <lane id=":J01_4_0" index="0" speed="13.89" length="14.40" shape="7.20,154.80 -7.20,154.80"/>
        <lane id=":J01_4_1" index="1" speed="13.89" length="14.40" shape="7.20,151.60 -7.20,151.60"/>
    </edge>
    <edge id=":J01_6" function="internal">
        <lane id=":J01_6_0" index="0" speed="8.67" length="3.71" shape="7.20,151.60 3.56,150.89"/>
    </edge>
    <edge id=":J01_14" function="internal">
        <lane id=":J01_14_0" index="0" speed="8.67" length="13.14" shape="3.56,150.89 3.35,150.85 0.60,148.60 -1.05,144.85 -1.60,139.60"/>
    </edge>
    <edge id=":J01_7" function="internal">
        <lane id=":J01_7_0" index="0" speed="6.51" length="9.03" shape="1.60,139.60 1.95,142.05 3.00,143.80 4.75,144.85 7.20,145.20"/>
    </edge>
    <edge id=":J01_8" function="internal">
        <lane id=":J01_8_0" index="0" speed="11.11" length="20.80" shape="1.60,139.60 1.60,160.40"/>
    </edge>
    <edge id=":J01_9" function="internal">
        <lane id=":J01_9_0" index="0" speed="8.67" length="16.85" shape="1.60,139.60 1.05,144.85 -0.60,148.60 -3.35,150.85 -7.20,151.60"/>
    </edge>
    <edge id=":J01_10" function="internal">
        <lane id=":J01_10_0" index="0" speed="6.51" length="9.03" shape="-7.20,145.20 -4.75,144.85 -3.00,143.80 -1.95,142.05 -1.60,139.60"/>
    </edge>
    <edge id=":J01_11" function="internal">
        <lane id=":J01_11_0" index="0" speed="13.89" length="14.40" shape="-7.20,145.20 7.20,145.20"/>
        <lane id=":J01_11_1" index="1" speed="13.89" length="14.40" shape="-7.20,148.40 7.20,148.40"/>
    </edge>
    <edge id=":J01_13" function="internal">
        <lane id=":J01_13_0" index="0" speed="8.67" length="3.71" shape="-7.20,148.40 -3.56,149.11"/>
    </edge>
    <edge id=":J01_15" function="internal">
        <lane id=":J01_15_0" index="0" speed="8.67" length="13.14" shape="-3.56,149.11 -3.35,149.15 -0.60,151.40 1.05,155.15 1.60,160.40"/>
    </edge>
    <edge id=":J02_0" function="internal">
        <lane id=":J02_0_0" index="0" speed="6.51" length="9.03" shape="-1.60,307.20 -1.95,304.75 -3.00,303.00 -4.75,301.95 -7.20,301.60"/>
    </edge>
    <edge id=":J02_1" function="internal">
        <lane id=":J02_1_0" index="0" speed="11.11" length="14.40" shape="-1.60,307.20 -1.60,292.80"/>
    </edge>
    <edge id=":J02_2" function="internal">
        <lane id=":J02_2_0" index="0" speed="8.00" length="14.19" shape="-1.60,307.20 -1.05,303.35 0.60,300.60 3.35,298.95 7.20,298.40"/>
    </edge>
    <edge id=":J02_3" function="internal">
        <lane id=":J02_3_0" index="0" speed="6.51" length="9.03" shape="7.20,301.60 4.75,301.95 3.00,303.00 1.95,304.75 1.60,307.20"/>
    </edge>
    <edge id=":J02_4" function="internal">
        <lane id=":J02_4_0" index="0" speed="11.11" length="14.40" shape="7.20,301.60 -7.20,301.60"/>
    </edge>
    <edge id=":J02_5" function="internal">
        <lane id=":J02_5_0" index="0" speed="8.00" length="14.19" shape="7.20,301.60 3.35,301.05 0.60,299.40 -1.05,296.65 -1.60,292.80"/>
    </edge>
    <edge id=":J02_6" function="internal">
        <lane id=":J02_6_0" index="0" speed="6.51" length="9.03" shape="1.60,292.80 1.95,295.25 3.00,297.00 4.75,298.05 7.20,298.40"/>
    </edge>
    <edge id=":J02_7" function="internal">
        <lane id=":J02_7_0" index="0" speed="11.11" length="14.40" shape="1.60,292.80 1.60,307.20"/>
    </edge>
    <edge id=":J02_8" function="internal">
        <lane id=":J02_8_0" index="0" speed="8.00" length="14.19" shape="1.60,292.80 1.05,296.65 -0.60,299.40 -3.35,301.05 -7.20,301.60"/>
    </edge>
    <edge id=":J02_9" function="internal">
        <lane id=":J02_9_0" index="0" speed="6.51" length="9.03" shape="-7.20,298.40 -4.75,298.05 -3.00,297.00 -1.95,295.25 -1.60,292.80"/>
    </edge>
    <edge id=":J02_10" function="internal">
        <lane id=":J02_10_0" index="0" speed="11.11" length="14.40" shape="-7.20,298.40 7.20,298.40"/>
    </edge>
    <edge id=":J02_11" function="internal">
        <lane id=":J02_11_0" index="0" speed="8.00" length="14.19" shape="-7.20,298.40 -3.35,298.95 -0.60,300.60 1.05,303.35 1.60,307.20"/>
    </edge>
    <edge id=":J10_0" function="internal">
        <lane id=":J10_0_0" index="0" speed="6.51" length="9.03" shape="145.20,7.20 144.85,4.75 143.80,3.00 142.05,1.95 139.60,1.60"/>
    </edge>
    <edge id=":J10_1" function="internal">
        <lane id=":J10_1_0" index="0" speed="11.11" length="14.40" shape="145.20,7.20 145.20,-7.20"/>
        <lane id=":J10_1_1" index="1" speed="11.11" length="14.40" shape="148.40,7.20 148.40,-7.20"/>
    </edge>
    <edge id=":J10_3" function="internal">
        <lane id=":J10_3_0" index="0" speed="8.67" length="3.71" shape="148.40,7.20 149.11,3.56"/>
    </edge>
    <edge id=":J10_14" function="internal">
        <lane id=":J10_14_0" index="0" speed="8.67" length="13.14" shape="149.11,3.56 149.15,3.35 151.40,0.60 155.15,-1.05 160.40,-1.60"/>
    </edge>
    <edge id=":J10_4" function="internal">
        <lane id=":J10_4_0" index="0" speed="6.51" length="9.03" shape="160.40,1.60 157.95,1.95 156.20,3.00 155.15,4.75 154.80,7.20"/>
    </edge>
    <edge id=":J10_5" function="internal">
        <lane id=":J10_5_0" index="0" speed="11.11" length="20.80" shape="160.40,1.60 139.60,1.60"/>
    </edge>
    <edge id=":J10_6" function="internal">
        <lane id=":J10_6_0" index="0" speed="8.67" length="16.85" shape="160.40,1.60 155.15,1.05 151.40,-0.60 149.15,-3.35 148.40,-7.20"/>
    </edge>
    <edge id=":J10_7" function="internal">
        <lane id=":J10_7_0" index="0" speed="6.51" length="9.03" shape="154.80,-7.20 155.15,-4.75 156.20,-3.00 157.95,-1.95 160.40,-1.60"/>
    </edge>
    <edge id=":J10_8" function="internal">
        <lane id=":J10_8_0" index="0" speed="11.11" length="14.40" shape="154.80,-7.20 154.80,7.20"/>
        <lane id=":J10_8_1" index="1" speed="11.11" length="14.40" shape="151.60,-7.20 151.60,7.20"/>
    </edge>
    <edge id=":J10_10" function="internal">
        <lane id=":J10_10_0" index="0" speed="8.67" length="3.71" shape="151.60,-7.20 150.89,-3.56"/>
    </edge>
    <edge id=":J10_15" function="internal">
        <lane id=":J10_15_0" index="0" speed="8.67" length="13.14" shape="150.89,-3.56 150.85,-3.35 148.60,-0.60 144.85,1.05 139.60,1.60"/>
    </edge>
    <edge id=":J10_11" function="internal">
        <lane id=":J10_11_0" index="0" speed="6.51" length="9.03" shape="139.60,-1.60 142.05,-1.95 143.80,-3.00 144.85,-4.75 145.20,-7.20"/>
    </edge>
    <edge id=":J10_12" function="internal">
        <lane id=":J10_12_0" index="0" speed="11.11" length="20.80" shape="139.60,-1.60 160.40,-1.60"/>
    </edge>
    <edge id=":J10_13" function="internal">
        <lane id=":J10_13_0" index="0" speed="8.67" length="16.85" shape="139.60,-1.60 144.85,-1.05 148.60,0.60 150.85,3.35 151.60,7.20"/>
    </edge>
    <edge id=":J11_0" function="internal">
        <lane id=":J11_0_0" index="0" speed="6.51" length="9.03" shape="145.20,160.40 144.85,157.95 143.80,156.20 142.05,155.15 139.60,154.80"/>
    </edge>
    <edge id=":J11_1" function="internal">
        <lane id=":J11_1_0" index="0" speed="11.11" length="20.80" shape="145.20,160.40 145.20,139.60"/>
        <lane id=":J11_1_1" index="1" speed="11.11" length="20.80" shape="148.40,160.40 148.40,139.60"/>
    </edge>
    <edge id=":J11_3" function="internal">
        <lane id=":J11_3_0" index="0" speed="9.26" length="19.35" shape="148.40,160.40 149.15,155.15 151.40,151.40 155.15,149.15 160.40,148.40"/>
    </edge>
    <edge id=":J11_4" function="internal">
        <lane id=":J11_4_0" index="0" speed="6.51" length="9.03" shape="160.40,154.80 157.95,155.15 156.20,156.20 155.15,157.95 154.80,160.40"/>
    </edge>
    <edge id=":J11_5" function="internal">
        <lane id=":J11_5_0" index="0" speed="13.89" length="20.80" shape="160.40,154.80 139.60,154.80"/>
        <lane id=":J11_5_1" index="1" speed="13.89" length="20.80" shape="160.40,151.60 139.60,151.60"/>
    </edge>
    <edge id=":J11_7" function="internal">
        <lane id=":J11_7_0" index="0" speed="9.26" length="5.01" shape="160.40,151.60 155.44,150.89"/>
    </edge>
    <edge id=":J11_16" function="internal">
        <lane id=":J11_16_0" index="0" speed="9.26" length="14.34" shape="155.44,150.89 155.15,150.85 151.40,148.60 149.15,144.85 148.40,139.60"/>
    </edge>
    <edge id=":J11_8" function="internal">
        <lane id=":J11_8_0" index="0" speed="6.51" length="9.03" shape="154.80,139.60 155.15,142.05 156.20,143.80 157.95,144.85 160.40,145.20"/>
    </edge>
    <edge id=":J11_9" function="internal">
        <lane id=":J11_9_0" index="0" speed="11.11" length="20.80" shape="154.80,139.60 154.80,160.40"/>
        <lane id=":J11_9_1" index="1" speed="11.11" length="20.80" shape="151.60,139.60 151.60,160.40"/>
    </edge>
    <edge id=":J11_11" function="internal">
        <lane id=":J11_11_0" index="0" speed="9.26" length="19.35" shape="151.60,139.60 150.85,144.85 148.60,148.60 144.85,150.85 139.60,151.60"/>
    </edge>
    <edge id=":J11_12" function="internal">
        <lane id=":J11_12_0" index="0" speed="6.51" length="9.03" shape="139.60,145.20 142.05,144.85 143.80,143.80 144.85,142.05 145.20,139.60"/>
    </edge>
    <edge id=":J11_13" function="internal">
        <lane id=":J11_13_0" index="0" speed="13.89" length="20.80" shape="139.60,145.20 160.40,145.20"/>
        <lane id=":J11_13_1" index="1" speed="13.89" length="20.80" shape="139.60,148.40 160.40,148.40"/>
    </edge>
    <edge id=":J11_15" function="internal">
        <lane id=":J11_15_0" index="0" speed="9.26" length="5.01" shape="139.60,148.40 144.56,149.11"/>
    </edge>
    <edge id=":J11_17" function="internal">
        <lane id=":J11_17_0" index="0" speed="9.26" length="14.34" shape="144.56,149.11 144.85,149.15 148.60,151.40 150.85,155.15 151.60,160.40"/>
    </edge>
    <edge id=":J12_0" function="internal">
        <lane id=":J12_0_0" index="0" speed="6.51" length="9.03" shape="145.20,307.20 144.85,304.75 143.80,303.00 142.05,301.95 139.60,301.60"/>
    </edge>
    <edge id=":J12_1" function="internal">
        <lane id=":J12_1_0" index="0" speed="11.11" length="14.40" shape="145.20,307.20 145.20,292.80"/>
        <lane id=":J12_1_1" index="1" speed="11.11" length="14.40" shape="148.40,307.20 148.40,292.80"/>
    </edge>
    <edge id=":J12_3" function="internal">
        <lane id=":J12_3_0" index="0" speed="8.67" length="3.71" shape="148.40,307.20 149.11,303.56"/>
    </edge>
    <edge id=":J12_14" function="internal">
        <lane id=":J12_14_0" index="0" speed="8.67" length="13.14" shape="149.11,303.56 149.15,303.35 151.40,300.60 155.15,298.95 160.40,298.40"/>
    </edge>
    <edge id=":J12_4" function="internal">
        <lane id=":J12_4_0" index="0" speed="6.51" length="9.03" shape="160.40,301.60 157.95,301.95 156.20,303.00 155.15,304.75 154.80,307.20"/>
    </edge>
    <edge id=":J12_5" function="internal">
        <lane id=":J12_5_0" index="0" speed="11.11" length="20.80" shape="160.40,301.60 139.60,301.60"/>
    </edge>
    <edge id=":J12_6" function="internal">
        <lane id=":J12_6_0" index="0" speed="8.67" length="16.85" shape="160.40,301.60 155.15,301.05 151.40,299.40 149.15,296.65 148.40,292.80"/>
    </edge>
    <edge id=":J12_7" function="internal">
        <lane id=":J12_7_0" index="0" speed="6.51" length="9.03" shape="154.80,292.80 155.15,295.25 156.20,297.00 157.95,298.05 160.40,298.40"/>
    </edge>
    <edge id=":J12_8" function="internal">
        <lane id=":J12_8_0" index="0" speed="11.11" length="14.40" shape="154.80,292.80 154.80,307.20"/>
        <lane id=":J12_8_1" index="1" speed="11.11" length="14.40" shape="151.60,292.80 151.60,307.20"/>
    </edge>
    <edge id=":J12_10" function="internal">
        <lane id=":J12_10_0" index="0" speed="8.67" length="3.71" shape="151.60,292.80 150.89,296.44"/>
    </edge>
    <edge id=":J12_15" function="internal">
        <lane id=":J12_15_0" index="0" speed="8.67" length="13.14" shape="150.89,296.44 150.85,296.65 148.60,299.40 144.85,301.05 139.60,301.60"/>
    </edge>
    <edge id=":J12_11" function="internal">
        <lane id=":J12_11_0" index="0" speed="6.51" length="9.03" shape="139.60,298.40 142.05,298.05 143.80,297.00 144.85,295.25 145.20,292.80"/>
    </edge>
    <edge id=":J12_12" function="internal">
        <lane id=":J12_12_0" index="0" speed="11.11" length="20.80" shape="139.60,298.40 160.40,298.40"/>
    </edge>
    <edge id=":J12_13" function="internal">
        <lane id=":J12_13_0" index="0" speed="8.67" length="16.85" shape="139.60,298.40 144.85,298.95 148.60,300.60 150.85,303.35 151.60,307.20"/>
    </edge>
    <edge id=":J20_0" function="internal">
        <lane id=":J20_0_0" index="0" speed="6.51" length="9.03" shape="298.40,7.20 298.05,4.75 297.00,3.00 295.25,1.95 292.80,1.60"/>
    </edge>
    <edge id=":J20_1" function="internal">
        <lane id=":J20_1_0" index="0" speed="11.11" length="14.40" shape="298.40,7.20 298.40,-7.20"/>
    </edge>
    <edge id=":J20_2" function="internal">
        <lane id=":J20_2_0" index="0" speed="8.00" length="14.19" shape="298.40,7.20 298.95,3.35 300.60,0.60 303.35,-1.05 307.20,-1.60"/>
    </edge>
    <edge id=":J20_3" function="internal">
        <lane id=":J20_3_0" index="0" speed="6.51" length="9.03" shape="307.20,1.60 304.75,1.95 303.00,3.00 301.95,4.75 301.60,7.20"/>
    </edge>
    <edge id=":J20_4" function="internal">
        <lane id=":J20_4_0" index="0" speed="11.11" length="14.40" shape="307.20,1.60 292.80,1.60"/>
    </edge>
    <edge id=":J20_5" function="internal">
        <lane id=":J20_5_0" index="0" speed="8.00" length="14.19" shape="307.20,1.60 303.35,1.05 300.60,-0.60 298.95,-3.35 298.40,-7.20"/>
    </edge>
    <edge id=":J20_6" function="internal">
        <lane id=":J20_6_0" index="0" speed="6.51" length="9.03" shape="301.60,-7.20 301.95,-4.75 303.00,-3.00 304.75,-1.95 307.20,-1.60"/>
    </edge>
    <edge id=":J20_7" function="internal">
        <lane id=":J20_7_0" index="0" speed="11.11" length="14.40" shape="301.60,-7.20 301.60,7.20"/>
    </edge>
    <edge id=":J20_8" function="internal">
        <lane id=":J20_8_0" index="0" speed="8.00" length="14.19" shape="301.60,-7.20 301.05,-3.35 299.40,-0.60 296.65,1.05 292.80,1.60"/>
    </edge>
    <edge id=":J20_9" function="internal">
        <lane id=":J20_9_0" index="0" speed="6.51" length="9.03" shape="292.80,-1.60 295.25,-1.95 297.00,-3.00 298.05,-4.75 298.40,-7.20"/>
    </edge>
    <edge id=":J20_10" function="internal">
        <lane id=":J20_10_0" index="0" speed="11.11" length="14.40" shape="292.80,-1.60 307.20,-1.60"/>
    </edge>
    <edge id=":J20_11" function="internal">
        <lane id=":J20_11_0" index="0" speed="8.00" length="14.19" shape="292.80,-1.60 296.65,-1.05 299.40,0.60 301.05,3.35 301.60,7.20"/>
    </edge>
    <edge id=":J21_0" function="internal">
        <lane id=":J21_0_0" index="0" speed="6.51" length="9.03" shape="298.40,160.40 298.05,157.95 297.00,156.20 295.25,155.15 292.80,154.80"/>
    </edge>
    <edge id=":J21_1" function="internal">
        <lane id=":J21_1_0" index="0" speed="11.11" length="20.80" shape="298.40,160.40 298.40,139.60"/>
    </edge>
    <edge id=":J21_2" function="internal">
        <lane id=":J21_2_0" index="0" speed="8.67" length="16.85" shape="298.40,160.40 298.95,155.15 300.60,151.40 303.35,149.15 307.20,148.40"/>
    </edge>
    <edge id=":J21_3" function="internal">
        <lane id=":J21_3_0" index="0" speed="6.51" length="9.03" shape="307.20,154.80 304.75,155.15 303.00,156.20 301.95,157.95 301.60,160.40"/>
    </edge>
    <edge id=":J21_4" function="internal">
        <lane id=":J21_4_0" index="0" speed="13.89" length="14.40" shape="307.20,154.80 292.80,154.80"/>
        <lane id=":J21_4_1" index="1" speed="13.89" length="14.40" shape="307.20,151.60 292.80,151.60"/>
    </edge>
    <edge id=":J21_6" function="internal">
        <lane id=":J21_6_0" index="0" speed="8.67" length="3.71" shape="307.20,151.60 303.56,150.89"/>
    </edge>
    <edge id=":J21_14" function="internal">
        <lane id=":J21_14_0" index="0" speed="8.67" length="13.14" shape="303.56,150.89 303.35,150.85 300.60,148.60 298.95,144.85 298.40,139.60"/>
    </edge>
    <edge id=":J21_7" function="internal">
        <lane id=":J21_7_0" index="0" speed="6.51" length="9.03" shape="301.60,139.60 301.95,142.05 303.00,143.80 304.75,144.85 307.20,145.20"/>
    </edge>
    <edge id=":J21_8" function="internal">
        <lane id=":J21_8_0" index="0" speed="11.11" length="20.80" shape="301.60,139.60 301.60,160.40"/>
    </edge>
    <edge id=":J21_9" function="internal">
        <lane id=":J21_9_0" index="0" speed="8.67" length="16.85" shape="301.60,139.60 301.05,144.85 299.40,148.60 296.65,150.85 292.80,151.60"/>
    </edge>
    <edge id=":J21_10" function="internal">
        <lane id=":J21_10_0" index="0" speed="6.51" length="9.03" shape="292.80,145.20 295.25,144.85 297.00,143.80 298.05,142.05 298.40,139.60"/>
    </edge>
    <edge id=":J21_11" function="internal">
        <lane id=":J21_11_0" index="0" speed="13.89" length="14.40" shape="292.80,145.20 307.20,145.20"/>
        <lane id=":J21_11_1" index="1" speed="13.89" length="14.40" shape="292.80,148.40 307.20,148.40"/>
    </edge>
    <edge id=":J21_13" function="internal">
        <lane id=":J21_13_0" index="0" speed="8.67" length="3.71" shape="292.80,148.40 296.44,149.11"/>
    </edge>
    <edge id=":J21_15" function="internal">
        <lane id=":J21_15_0" index="0" speed="8.67" length="13.14" shape="296.44,149.11 296.65,149.15 299.40,151.40 301.05,155.15 301.60,160.40"/>
    </edge>
    <edge id=":J22_0" function="internal">
        <lane id=":J22_0_0" index="0" speed="6.51" length="9.03" shape="298.40,307.20 298.05,304.75 297.00,303.00 295.25,301.95 292.80,301.60"/>
    </edge>
    <edge id=":J22_1" function="internal">
        <lane id=":J22_1_0" index="0" speed="11.11" length="14.40" shape="298.40,307.20 298.40,292.80"/>
    </edge>
    <edge id=":J22_2" function="internal">
        <lane id=":J22_2_0" index="0" speed="8.00" length="14.19" shape="298.40,307.20 298.95,303.35 300.60,300.60 303.35,298.95 307.20,298.40"/>
    </edge>
    <edge id=":J22_3" function="internal">
        <lane id=":J22_3_0" index="0" speed="6.51" length="9.03" shape="307.20,301.60 304.75,301.95 303.00,303.00 301.95,304.75 301.60,307.20"/>
    </edge>
    <edge id=":J22_4" function="internal">
        <lane id=":J22_4_0" index="0" speed="11.11" length="14.40" shape="307.20,301.60 292.80,301.60"/>
    </edge>
    <edge id=":J22_5" function="internal">
        <lane id=":J22_5_0" index="0" speed="8.00" length="14.19" shape="307.20,301.60 303.35,301.05 300.60,299.40 298.95,296.65 298.40,292.80"/>
    </edge>
    <edge id=":J22_6" function="internal">
        <lane id=":J22_6_0" index="0" speed="6.51" length="9.03" shape="301.60,292.80 301.95,295.25 303.00,297.00 304.75,298.05 307.20,298.40"/>
    </edge>
    <edge id=":J22_7" function="internal">
        <lane id=":J22_7_0" index="0" speed="11.11" length="14.40" shape="301.60,292.80 301.60,307.20"/>
    </edge>
    <edge id=":J22_8" function="internal">
        <lane id=":J22_8_0" index="0" speed="8.00" length="14.19" shape="301.60,292.80 301.05,296.65 299.40,299.40 296.65,301.05 292.80,301.60"/>
    </edge>
    <edge id=":J22_9" function="internal">
        <lane id=":J22_9_0" index="0" speed="6.51" length="9.03" shape="292.80,298.40 295.25,298.05 297.00,297.00 298.05,295.25 298.40,292.80"/>
    </edge>
    <edge id=":J22_10" function="internal">
        <lane id=":J22_10_0" index="0" speed="11.11" length="14.40" shape="292.80,298.40 307.20,298.40"/>
    </edge>
    <edge id=":J22_11" function="internal">
        <lane id=":J22_11_0" index="0" speed="8.00" length="14.19" shape="292.80,298.40 296.65,298.95 299.40,300.60 301.05,303.35 301.60,307.20"/>
    </edge>

    <edge id="J00_J01" from="J00" to="J01" priority="1">
        <lane id="J00_J01_0" index="0" speed="11.11" length="132.40" shape="1.60,7.20 1.60,139.60"/>
    </edge>
    <edge id="J00_J10" from="J00" to="J10" priority="1">
        <lane id="J00_J10_0" index="0" speed="11.11" length="132.40" shape="7.20,-1.60 139.60,-1.60"/>
    </edge>
    <edge id="J01_J00" from="J01" to="J00" priority="1">
        <lane id="J01_J00_0" index="0" speed="11.11" length="132.40" shape="-1.60,139.60 -1.60,7.20"/>
    </edge>
    <edge id="J01_J02" from="J01" to="J02" priority="1">
        <lane id="J01_J02_0" index="0" speed="11.11" length="132.40" shape="1.60,160.40 1.60,292.80"/>
    </edge>
    <edge id="J01_J11" from="J01" to="J11" priority="3">
        <lane id="J01_J11_0" index="0" speed="13.89" length="132.40" shape="7.20,145.20 139.60,145.20"/>
        <lane id="J01_J11_1" index="1" speed="13.89" length="132.40" shape="7.20,148.40 139.60,148.40"/>
    </edge>
    <edge id="J02_J01" from="J02" to="J01" priority="1">
        <lane id="J02_J01_0" index="0" speed="11.11" length="132.40" shape="-1.60,292.80 -1.60,160.40"/>
    </edge>
    <edge id="J02_J12" from="J02" to="J12" priority="1">
        <lane id="J02_J12_0" index="0" speed="11.11" length="132.40" shape="7.20,298.40 139.60,298.40"/>
    </edge>
    <edge id="J10_J00" from="J10" to="J00" priority="1">
        <lane id="J10_J00_0" index="0" speed="11.11" length="132.40" shape="139.60,1.60 7.20,1.60"/>
    </edge>
    <edge id="J10_J11" from="J10" to="J11" priority="2">
        <lane id="J10_J11_0" index="0" speed="11.11" length="132.40" shape="154.80,7.20 154.80,139.60"/>
        <lane id="J10_J11_1" index="1" speed="11.11" length="132.40" shape="151.60,7.20 151.60,139.60"/>
    </edge>
    <edge id="J10_J20" from="J10" to="J20" priority="1">
        <lane id="J10_J20_0" index="0" speed="11.11" length="132.40" shape="160.40,-1.60 292.80,-1.60"/>
    </edge>
    <edge id="J11_J01" from="J11" to="J01" priority="3">
        <lane id="J11_J01_0" index="0" speed="13.89" length="132.40" shape="139.60,154.80 7.20,154.80"/>
        <lane id="J11_J01_1" index="1" speed="13.89" length="132.40" shape="139.60,151.60 7.20,151.60"/>
    </edge>
    <edge id="J11_J10" from="J11" to="J10" priority="2">
        <lane id="J11_J10_0" index="0" speed="11.11" length="132.40" shape="145.20,139.60 145.20,7.20"/>
        <lane id="J11_J10_1" index="1" speed="11.11" length="132.40" shape="148.40,139.60 148.40,7.20"/>
    </edge>
    <edge id="J11_J12" from="J11" to="J12" priority="2">
        <lane id="J11_J12_0" index="0" speed="11.11" length="132.40" shape="154.80,160.40 154.80,292.80"/>
        <lane id="J11_J12_1" index="1" speed="11.11" length="132.40" shape="151.60,160.40 151.60,292.80"/>
    </edge>
    <edge id="J11_J21" from="J11" to="J21" priority="3">
        <lane id="J11_J21_0" index="0" speed="13.89" length="132.40" shape="160.40,145.20 292.80,145.20"/>
        <lane id="J11_J21_1" index="1" speed="13.89" length="132.40" shape="160.40,148.40 292.80,148.40"/>
    </edge>
    <edge id="J12_J02" from="J12" to="J02" priority="1">
        <lane id="J12_J02_0" index="0" speed="11.11" length="132.40" shape="139.60,301.60 7.20,301.60"/>
    </edge>
    <edge id="J12_J11" from="J12" to="J11" priority="2">
        <lane id="J12_J11_0" index="0" speed="11.11" length="132.40" shape="145.20,292.80 145.20,160.40"/>
        <lane id="J12_J11_1" index="1" speed="11.11" length="132.40" shape="148.40,292.80 148.40,160.40"/>
    </edge>
    <edge id="J12_J22" from="J12" to="J22" priority="1">
        <lane id="J12_J22_0" index="0" speed="11.11" length="132.40" shape="160.40,298.40 292.80,298.40"/>
    </edge>
    <edge id="J20_J10" from="J20" to="J10" priority="1">
        <lane id="J20_J10_0" index="0" speed="11.11" length="132.40" shape="292.80,1.60 160.40,1.60"/>
    </edge>
    <edge id="J20_J21" from="J20" to="J21" priority="1">
        <lane id="J20_J21_0" index="0" speed="11.11" length="132.40" shape="301.60,7.20 301.60,139.60"/>
    </edge>
    <edge id="J21_J11" from="J21" to="J11" priority="3">
        <lane id="J21_J11_0" index="0" speed="13.89" length="132.40" shape="292.80,154.80 160.40,154.80"/>
        <lane id="J21_J11_1" index="1" speed="13.89" length="132.40" shape="292.80,151.60 160.40,151.60"/>
    </edge>
    <edge id="J21_J20" from="J21" to="J20" priority="1">
        <lane id="J21_J20_0" index="0" speed="11.11" length="132.40" shape="298.40,139.60 298.40,7.20"/>
    </edge>
    <edge id="J21_J22" from="J21" to="J22" priority="1">
        <lane id="J21_J22_0" index="0" speed="11.11" length="132.40" shape="301.60,160.40 301.60,292.80"/>
    </edge>
    <edge id="J22_J12" from="J22" to="J12" priority="1">
        <lane id="J22_J12_0" index="0" speed="11.11" length="132.40" shape="292.80,301.60 160.40,301.60"/>
    </edge>
    <edge id="J22_J21" from="J22" to="J21" priority="1">
        <lane id="J22_J21_0" index="0" speed="11.11" length="132.40" shape="298.40,292.80 298.40,160.40"/>
    </edge>
    <edge id="in_E0" from="E0" to="J20" priority="1">
        <lane id="in_E0_0" index="0" speed="11.11" length="112.80" shape="420.00,1.60 307.20,1.60"/>
    </edge>
    <edge id="in_E1" from="E1" to="J21" priority="3">
        <lane id="in_E1_0" index="0" speed="13.89" length="112.80" shape="420.00,154.80 307.20,154.80"/>
        <lane id="in_E1_1" index="1" speed="13.89" length="112.80" shape="420.00,151.60 307.20,151.60"/>
    </edge>
    <edge id="in_E2" from="E2" to="J22" priority="1">
        <lane id="in_E2_0" index="0" speed="11.11" length="112.80" shape="420.00,301.60 307.20,301.60"/>
    </edge>
    <edge id="in_N0" from="N0" to="J02" priority="1">
        <lane id="in_N0_0" index="0" speed="11.11" length="112.80" shape="-1.60,420.00 -1.60,307.20"/>
    </edge>
    <edge id="in_N1" from="N1" to="J12" priority="2">
        <lane id="in_N1_0" index="0" speed="11.11" length="112.80" shape="145.20,420.00 145.20,307.20"/>
        <lane id="in_N1_1" index="1" speed="11.11" length="112.80" shape="148.40,420.00 148.40,307.20"/>
    </edge>
    <edge id="in_N2" from="N2" to="J22" priority="1">
        <lane id="in_N2_0" index="0" speed="11.11" length="112.80" shape="298.40,420.00 298.40,307.20"/>
    </edge>
    <edge id="in_S0" from="S0" to="J00" priority="1">
        <lane id="in_S0_0" index="0" speed="11.11" length="112.80" shape="1.60,-120.00 1.60,-7.20"/>
    </edge>
    <edge id="in_S1" from="S1" to="J10" priority="2">
        <lane id="in_S1_0" index="0" speed="11.11" length="112.80" shape="154.80,-120.00 154.80,-7.20"/>
        <lane id="in_S1_1" index="1" speed="11.11" length="112.80" shape="151.60,-120.00 151.60,-7.20"/>
    </edge>
    <edge id="in_S2" from="S2" to="J20" priority="1">
        <lane id="in_S2_0" index="0" speed="11.11" length="112.80" shape="301.60,-120.00 301.60,-7.20"/>
    </edge>
    <edge id="in_W0" from="W0" to="J00" priority="1">
        <lane id="in_W0_0" index="0" speed="11.11" length="112.80" shape="-120.00,-1.60 -7.20,-1.60"/>
    </edge>
    <edge id="in_W1" from="W1" to="J01" priority="3">
        <lane id="in_W1_0" index="0" speed="13.89" length="112.80" shape="-120.00,145.20 -7.20,145.20"/>
        <lane id="in_W1_1" index="1" speed="13.89" length="112.80" shape="-120.00,148.40 -7.20,148.40"/>
    </edge>
    <edge id="in_W2" from="W2" to="J02" priority="1">
        <lane id="in_W2_0" index="0" speed="11.11" length="112.80" shape="-120.00,298.40 -7.20,298.40"/>
    </edge>
    <edge id="out_E0" from="J20" to="E0" priority="1">
        <lane id="out_E0_0" index="0" speed="11.11" length="112.80" shape="307.20,-1.60 420.00,-1.60"/>
    </edge>
    <edge id="out_E1" from="J21" to="E1" priority="3">
        <lane id="out_E1_0" index="0" speed="13.89" length="112.80" shape="307.20,145.20 420.00,145.20"/>
        <lane id="out_E1_1" index="1" speed="13.89" length="112.80" shape="307.20,148.40 420.00,148.40"/>
    </edge>
    <edge id="out_E2" from="J22" to="E2" priority="1">
        <lane id="out_E2_0" index="0" speed="11.11" length="112.80" shape="307.20,298.40 420.00,298.40"/>
    </edge>
    <edge id="out_N0" from="J02" to="N0" priority="1">
        <lane id="out_N0_0" index="0" speed="11.11" length="112.80" shape="1.60,307.20 1.60,420.00"/>
    </edge>
    <edge id="out_N1" from="J12" to="N1" priority="2">
        <lane id="out_N1_0" index="0" speed="11.11" length="112.80" shape="154.80,307.20 154.80,420.00"/>
        <lane id="out_N1_1" index="1" speed="11.11" length="112.80" shape="151.60,307.20 151.60,420.00"/>
    </edge>
    <edge id="out_N2" from="J22" to="N2" priority="1">
        <lane id="out_N2_0" index="0" speed="11.11" length="112.80" shape="301.60,307.20 301.60,420.00"/>
    </edge>
    <edge id="out_S0" from="J00" to="S0" priority="1">
        <lane id="out_S0_0" index="0" speed="11.11" length="112.80" shape="-1.60,-7.20 -1.60,-120.00"/>
    </edge>
    <edge id="out_S1" from="J10" to="S1" priority="2">
        <lane id="out_S1_0" index="0" speed="11.11" length="112.80" shape="145.20,-7.20 145.20,-120.00"/>
        <lane id="out_S1_1" index="1" speed="11.11" length="112.80" shape="148.40,-7.20 148.40,-120.00"/>
    </edge>
    <edge id="out_S2" from="J20" to="S2" priority="1">
        <lane id="out_S2_0" index="0" speed="11.11" length="112.80" shape="298.40,-7.20 298.40,-120.00"/>
    </edge>
    <edge id="out_W0" from="J00" to="W0" priority="1">
        <lane id="out_W0_0" index="0" speed="11.11" length="112.80" shape="-7.20,1.60 -120.00,1.60"/>
    </edge>
    <edge id="out_W1" from="J01" to="W1" priority="3">
        <lane id="out_W1_0" index="0" speed="13.89" length="112.80" shape="-7.20,154.80 -120.00,154.80"/>
        <lane id="out_W1_1" index="1" speed="13.89" length="112.80" shape="-7.20,151.60 -120.00,151.60"/>
    </edge>
    <edge id="out_W2" from="J02" to="W2" priority="1">
        <lane id="out_W2_0" index="0" speed="11.11" length="112.80" shape="-7.20,301.60 -120.00,301.60"/>
    </edge>

    <junction id="E0" type="dead_end" x="420.00" y="0.00" incLanes="out_E0_0" intLanes="" shape="420.00,0.00 420.00,-3.20 420.00,0.00"/>
    <junction id="E1" type="dead_end" x="420.00" y="150.00" incLanes="out_E1_0 out_E1_1" intLanes="" shape="420.00,150.00 420.00,143.60 420.00,150.00"/>
    <junction id="E2" type="dead_end" x="420.00" y="300.00" incLanes="out_E2_0" intLanes="" shape="420.00,300.00 420.00,296.80 420.00,300.00"/>
    <junction id="J00" type="right_before_left" x="0.00" y="0.00" incLanes="J01_J00_0 J10_J00_0 in_S0_0 in_W0_0" intLanes=":J00_0_0 :J00_1_0 :J00_2_0 :J00_3_0 :J00_4_0 :J00_5_0 :J00_6_0 :J00_7_0 :J00_8_0 :J00_9_0 :J00_10_0 :J00_11_0" shape="-3.20,7.20 3.20,7.20 3.64,4.98 4.20,4.20 4.98,3.64 5.98,3.31 7.20,3.20 7.20,-3.20 4.98,-3.64 4.20,-4.20 3.64,-4.98 3.31,-5.98 3.20,-7.20 -3.20,-7.20 -3.64,-4.98 -4.20,-4.20 -4.98,-3.64 -5.98,-3.31 -7.20,-3.20 -7.20,3.20 -4.98,3.64 -4.20,4.20 -3.64,4.98 -3.31,5.98">
        <request index="0"  response="000000000000" foes="000100010000" cont="0"/>
        <request index="1"  response="111000000000" foes="111100110000" cont="0"/>
        <request index="2"  response="110111000000" foes="110111110000" cont="0"/>
        <request index="3"  response="000000000000" foes="100010000000" cont="0"/>
        <request index="4"  response="000000000111" foes="100110000111" cont="0"/>
        <request index="5"  response="111000000110" foes="111110000110" cont="0"/>
        <request index="6"  response="000000000000" foes="010000000100" cont="0"/>
        <request index="7"  response="000000111000" foes="110000111100" cont="0"/>
        <request index="8"  response="000000110011" foes="110000110111" cont="0"/>
        <request index="9"  response="000000000000" foes="000000100010" cont="0"/>
        <request index="10" response="000111000000" foes="000111100110" cont="0"/>
        <request index="11" response="000110011000" foes="000110111110" cont="0"/>
    </junction>
    <junction id="J01" type="priority" x="0.00" y="150.00" incLanes="J02_J01_0 J11_J01_0 J11_J01_1 J00_J01_0 in_W1_0 in_W1_1" intLanes=":J01_0_0 :J01_1_0 :J01_2_0 :J01_3_0 :J01_4_0 :J01_4_1 :J01_14_0 :J01_7_0 :J01_8_0 :J01_9_0 :J01_10_0 :J01_11_0 :J01_11_1 :J01_15_0" shape="-3.20,160.40 3.20,160.40 3.64,158.18 4.20,157.40 4.98,156.84 5.98,156.51 7.20,156.40 7.20,143.60 4.98,143.16 4.20,142.60 3.64,141.82 3.31,140.82 3.20,139.60 -3.20,139.60 -3.64,141.82 -4.20,142.60 -4.98,143.16 -5.98,143.49 -7.20,143.60 -7.20,156.40 -4.98,156.84 -4.20,157.40 -3.64,158.18 -3.31,159.18">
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
    <junction id="J02" type="right_before_left" x="0.00" y="300.00" incLanes="in_N0_0 J12_J02_0 J01_J02_0 in_W2_0" intLanes=":J02_0_0 :J02_1_0 :J02_2_0 :J02_3_0 :J02_4_0 :J02_5_0 :J02_6_0 :J02_7_0 :J02_8_0 :J02_9_0 :J02_10_0 :J02_11_0" shape="-3.20,307.20 3.20,307.20 3.64,304.98 4.20,304.20 4.98,303.64 5.98,303.31 7.20,303.20 7.20,296.80 4.98,296.36 4.20,295.80 3.64,295.02 3.31,294.02 3.20,292.80 -3.20,292.80 -3.64,295.02 -4.20,295.80 -4.98,296.36 -5.98,296.69 -7.20,296.80 -7.20,303.20 -4.98,303.64 -4.20,304.20 -3.64,304.98 -3.31,305.98">
        <request index="0"  response="000000000000" foes="000100010000" cont="0"/>
        <request index="1"  response="111000000000" foes="111100110000" cont="0"/>
        <request index="2"  response="110011000000" foes="110111110000" cont="0"/>
        <request index="3"  response="000000000000" foes="100010000000" cont="0"/>
        <request index="4"  response="000000000111" foes="100110000111" cont="0"/>
        <request index="5"  response="111000000110" foes="111110000110" cont="0"/>
        <request index="6"  response="000000000000" foes="010000000100" cont="0"/>
        <request index="7"  response="000000111000" foes="110000111100" cont="0"/>
        <request index="8"  response="000000110111" foes="110000110111" cont="0"/>
        <request index="9"  response="000000000000" foes="000000100010" cont="0"/>
        <request index="10" response="000111000000" foes="000111100110" cont="0"/>
        <request index="11" response="000110011000" foes="000110111110" cont="0"/>
    </junction>
    <junction id="J10" type="priority" x="150.00" y="0.00" incLanes="J11_J10_0 J11_J10_1 J20_J10_0 in_S1_0 in_S1_1 J00_J10_0" intLanes=":J10_0_0 :J10_1_0 :J10_1_1 :J10_14_0 :J10_4_0 :J10_5_0 :J10_6_0 :J10_7_0 :J10_8_0 :J10_8_1 :J10_15_0 :J10_11_0 :J10_12_0 :J10_13_0" shape="143.60,7.20 156.40,7.20 156.84,4.98 157.40,4.20 158.18,3.64 159.18,3.31 160.40,3.20 160.40,-3.20 158.18,-3.64 157.40,-4.20 156.84,-4.98 156.51,-5.98 156.40,-7.20 143.60,-7.20 143.16,-4.98 142.60,-4.20 141.82,-3.64 140.82,-3.31 139.60,-3.20 139.60,3.20 141.82,3.64 142.60,4.20 143.16,4.98 143.49,5.98">
        <request index="0"  response="00000000000000" foes="00010000100000" cont="0"/>
        <request index="1"  response="00000000000000" foes="11110001100000" cont="0"/>
        <request index="2"  response="00000000000000" foes="11110001100000" cont="0"/>
        <request index="3"  response="00001110000000" foes="11001111100000" cont="1"/>
        <request index="4"  response="00001100000000" foes="00001100000000" cont="0"/>
        <request index="5"  response="00011100001111" foes="10011100001111" cont="0"/>
        <request index="6"  response="01011100001110" foes="01011100001110" cont="0"/>
        <request index="7"  response="00000000000000" foes="01000000001000" cont="0"/>
        <request index="8"  response="00000000000000" foes="11000001111000" cont="0"/>
        <request index="9"  response="00000000000000" foes="11000001111000" cont="0"/>
        <request index="10" response="00000000000111" foes="11000001100111" cont="1"/>
        <request index="11" response="00000000000110" foes="00000000000110" cont="0"/>
        <request index="12" response="00011110001110" foes="00011111001110" cont="0"/>
        <request index="13" response="00011100101110" foes="00011100101110" cont="0"/>
    </junction>
    <junction id="J11" type="priority" x="150.00" y="150.00" incLanes="J12_J11_0 J12_J11_1 J21_J11_0 J21_J11_1 J10_J11_0 J10_J11_1 J01_J11_0 J01_J11_1" intLanes=":J11_0_0 :J11_1_0 :J11_1_1 :J11_3_0 :J11_4_0 :J11_5_0 :J11_5_1 :J11_16_0 :J11_8_0 :J11_9_0 :J11_9_1 :J11_11_0 :J11_12_0 :J11_13_0 :J11_13_1 :J11_17_0" shape="143.60,160.40 156.40,160.40 156.84,158.18 157.40,157.40 158.18,156.84 159.18,156.51 160.40,156.40 160.40,143.60 158.18,143.16 157.40,142.60 156.84,141.82 156.51,140.82 156.40,139.60 143.60,139.60 143.16,141.82 142.60,142.60 141.82,143.16 140.82,143.49 139.60,143.60 139.60,156.40 141.82,156.84 142.60,157.40 143.16,158.18 143.49,159.18">
        <request index="0"  response="0000000001100000" foes="0000000001100000" cont="0"/>
        <request index="1"  response="1111000011100000" foes="1111100011100000" cont="0"/>
        <request index="2"  response="1111000011100000" foes="1111100011100000" cont="0"/>
        <request index="3"  response="1110011011100000" foes="1110011011100000" cont="0"/>
        <request index="4"  response="0000000000000000" foes="0000011000000000" cont="0"/>
        <request index="5"  response="0000000000000000" foes="1000111000001111" cont="0"/>
        <request index="6"  response="0000000000000000" foes="1000111000001111" cont="0"/>
        <request index="7"  response="0110000000000000" foes="0110111000001110" cont="1"/>
        <request index="8"  response="0110000000000000" foes="0110000000000000" cont="0"/>
        <request index="9"  response="1110000011110000" foes="1110000011111000" cont="0"/>
        <request index="10" response="1110000011110000" foes="1110000011111000" cont="0"/>
        <request index="11" response="1110000011100110" foes="1110000011100110" cont="0"/>
        <request index="12" response="0000000000000000" foes="0000000000000110" cont="0"/>
        <request index="13" response="0000000000000000" foes="0000111110001110" cont="0"/>
        <request index="14" response="0000000000000000" foes="0000111110001110" cont="0"/>
        <request index="15" response="0000000001100000" foes="0000111001101110" cont="1"/>
    </junction>
    <junction id="J12" type="priority" x="150.00" y="300.00" incLanes="in_N1_0 in_N1_1 J22_J12_0 J11_J12_0 J11_J12_1 J02_J12_0" intLanes=":J12_0_0 :J12_1_0 :J12_1_1 :J12_14_0 :J12_4_0 :J12_5_0 :J12_6_0 :J12_7_0 :J12_8_0 :J12_8_1 :J12_15_0 :J12_11_0 :J12_12_0 :J12_13_0" shape="143.60,307.20 156.40,307.20 156.84,304.98 157.40,304.20 158.18,303.64 159.18,303.31 160.40,303.20 160.40,296.80 158.18,296.36 157.40,295.80 156.84,295.02 156.51,294.02 156.40,292.80 143.60,292.80 143.16,295.02 142.60,295.80 141.82,296.36 140.82,296.69 139.60,296.80 139.60,303.20 141.82,303.64 142.60,304.20 143.16,304.98 143.49,305.98">
        <request index="0"  response="00000000000000" foes="00010000100000" cont="0"/>
        <request index="1"  response="00000000000000" foes="11110001100000" cont="0"/>
        <request index="2"  response="00000000000000" foes="11110001100000" cont="0"/>
        <request index="3"  response="00001110000000" foes="11001111100000" cont="1"/>
        <request index="4"  response="00001100000000" foes="00001100000000" cont="0"/>
        <request index="5"  response="00011100001111" foes="10011100001111" cont="0"/>
        <request index="6"  response="01011100001110" foes="01011100001110" cont="0"/>
        <request index="7"  response="00000000000000" foes="01000000001000" cont="0"/>
        <request index="8"  response="00000000000000" foes="11000001111000" cont="0"/>
        <request index="9"  response="00000000000000" foes="11000001111000" cont="0"/>
        <request index="10" response="00000000000111" foes="11000001100111" cont="1"/>
        <request index="11" response="00000000000110" foes="00000000000110" cont="0"/>
        <request index="12" response="00011110001110" foes="00011111001110" cont="0"/>
        <request index="13" response="00011100101110" foes="00011100101110" cont="0"/>
    </junction>
    <junction id="J20" type="right_before_left" x="300.00" y="0.00" incLanes="J21_J20_0 in_E0_0 in_S2_0 J10_J20_0" intLanes=":J20_0_0 :J20_1_0 :J20_2_0 :J20_3_0 :J20_4_0 :J20_5_0 :J20_6_0 :J20_7_0 :J20_8_0 :J20_9_0 :J20_10_0 :J20_11_0" shape="296.80,7.20 303.20,7.20 303.64,4.98 304.20,4.20 304.98,3.64 305.98,3.31 307.20,3.20 307.20,-3.20 304.98,-3.64 304.20,-4.20 303.64,-4.98 303.31,-5.98 303.20,-7.20 296.80,-7.20 296.36,-4.98 295.80,-4.20 295.02,-3.64 294.02,-3.31 292.80,-3.20 292.80,3.20 295.02,3.64 295.80,4.20 296.36,4.98 296.69,5.98">
        <request index="0"  response="000000000000" foes="000100010000" cont="0"/>
        <request index="1"  response="111000000000" foes="111100110000" cont="0"/>
        <request index="2"  response="110111000000" foes="110111110000" cont="0"/>
        <request index="3"  response="000000000000" foes="100010000000" cont="0"/>
        <request index="4"  response="000000000111" foes="100110000111" cont="0"/>
        <request index="5"  response="011000000110" foes="111110000110" cont="0"/>
        <request index="6"  response="000000000000" foes="010000000100" cont="0"/>
        <request index="7"  response="000000111000" foes="110000111100" cont="0"/>
        <request index="8"  response="000000110011" foes="110000110111" cont="0"/>
        <request index="9"  response="000000000000" foes="000000100010" cont="0"/>
        <request index="10" response="000111000000" foes="000111100110" cont="0"/>
        <request index="11" response="000110111000" foes="000110111110" cont="0"/>
    </junction>
    <junction id="J21" type="priority" x="300.00" y="150.00" incLanes="J22_J21_0 in_E1_0 in_E1_1 J20_J21_0 J11_J21_0 J11_J21_1" intLanes=":J21_0_0 :J21_1_0 :J21_2_0 :J21_3_0 :J21_4_0 :J21_4_1 :J21_14_0 :J21_7_0 :J21_8_0 :J21_9_0 :J21_10_0 :J21_11_0 :J21_11_1 :J21_15_0" shape="296.80,160.40 303.20,160.40 303.64,158.18 304.20,157.40 304.98,156.84 305.98,156.51 307.20,156.40 307.20,143.60 304.98,143.16 304.20,142.60 303.64,141.82 303.31,140.82 303.20,139.60 296.80,139.60 296.36,141.82 295.80,142.60 295.02,143.16 294.02,143.49 292.80,143.60 292.80,156.40 295.02,156.84 295.80,157.40 296.36,158.18 296.69,159.18">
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
    <junction id="J22" type="right_before_left" x="300.00" y="300.00" incLanes="in_N2_0 in_E2_0 J21_J22_0 J12_J22_0" intLanes=":J22_0_0 :J22_1_0 :J22_2_0 :J22_3_0 :J22_4_0 :J22_5_0 :J22_6_0 :J22_7_0 :J22_8_0 :J22_9_0 :J22_10_0 :J22_11_0" shape="296.80,307.20 303.20,307.20 303.64,304.98 304.20,304.20 304.98,303.64 305.98,303.31 307.20,303.20 307.20,296.80 304.98,296.36 304.20,295.80 303.64,295.02 303.31,294.02 303.20,292.80 296.80,292.80 296.36,295.02 295.80,295.80 295.02,296.36 294.02,296.69 292.80,296.80 292.80,303.20 295.02,303.64 295.80,304.20 296.36,304.98 296.69,305.98">
        <request index="0"  response="000000000000" foes="000100010000" cont="0"/>
        <request index="1"  response="111000000000" foes="111100110000" cont="0"/>
        <request index="2"  response="110011000000" foes="110111110000" cont="0"/>
        <request index="3"  response="000000000000" foes="100010000000" cont="0"/>
        <request index="4"  response="000000000111" foes="100110000111" cont="0"/>
        <request index="5"  response="011000000110" foes="111110000110" cont="0"/>
        <request index="6"  response="000000000000" foes="010000000100" cont="0"/>
        <request index="7"  response="000000111000" foes="110000111100" cont="0"/>
        <request index="8"  response="000000110111" foes="110000110111" cont="0"/>
        <request index="9"  response="000000000000" foes="000000100010" cont="0"/>
        <request index="10" response="000111000000" foes="000111100110" cont="0"/>
        <request index="11" response="000110111000" foes="000110111110" cont="0"/>
    </junction>
    <junction id="N0" type="dead_end" x="0.00" y="420.00" incLanes="out_N0_0" intLanes="" shape="0.00,420.00 3.20,420.00 0.00,420.00"/>
    <junction id="N1" type="dead_end" x="150.00" y="420.00" incLanes="out_N1_0 out_N1_1" intLanes="" shape="150.00,420.00 156.40,420.00 150.00,420.00"/>
    <junction id="N2" type="dead_end" x="300.00" y="420.00" incLanes="out_N2_0" intLanes="" shape="300.00,420.00 303.20,420.00 300.00,420.00"/>
    <junction id="S0" type="dead_end" x="0.00" y="-120.00" incLanes="out_S0_0" intLanes="" shape="0.00,-120.00 -3.20,-120.00 0.00,-120.00"/>
    <junction id="S1" type="dead_end" x="150.00" y="-120.00" incLanes="out_S1_0 out_S1_1" intLanes="" shape="150.00,-120.00 143.60,-120.00 150.00,-120.00"/>
    <junction id="S2" type="dead_end" x="300.00" y="-120.00" incLanes="out_S2_0" intLanes="" shape="300.00,-120.00 296.80,-120.00 300.00,-120.00"/>
    <junction id="W0" type="dead_end" x="-120.00" y="0.00" incLanes="out_W0_0" intLanes="" shape="-120.00,0.00 -120.00,3.20 -120.00,0.00"/>
    <junction id="W1" type="dead_end" x="-120.00" y="150.00" incLanes="out_W1_0 out_W1_1" intLanes="" shape="-120.00,150.00 -120.00,156.40 -120.00,150.00"/>
    <junction id="W2" type="dead_end" x="-120.00" y="300.00" incLanes="out_W2_0" intLanes="" shape="-120.00,300.00 -120.00,303.20 -120.00,300.00"/>

    <junction id=":J01_14_0" type="internal" x="3.56" y="150.89" incLanes=":J01_6_0 in_W1_0 in_W1_1" intLanes=":J01_1_0 :J01_2_0 :J01_8_0 :J01_9_0 :J01_10_0 :J01_11_0 :J01_11_1"/>
    <junction id=":J01_15_0" type="internal" x="-3.56" y="149.11" incLanes=":J01_13_0 J11_J01_0 J11_J01_1" intLanes=":J01_1_0 :J01_2_0 :J01_3_0 :J01_4_0 :J01_4_1 :J01_8_0 :J01_9_0"/>
    <junction id=":J10_14_0" type="internal" x="149.11" y="3.56" incLanes=":J10_3_0 in_S1_0 in_S1_1" intLanes=":J10_5_0 :J10_6_0 :J10_7_0 :J10_8_0 :J10_8_1 :J10_12_0 :J10_13_0"/>
    <junction id=":J10_15_0" type="internal" x="150.89" y="-3.56" incLanes=":J10_10_0 J11_J10_0 J11_J10_1" intLanes=":J10_0_0 :J10_1_0 :J10_1_1 :J10_5_0 :J10_6_0 :J10_12_0 :J10_13_0"/>
    <junction id=":J11_16_0" type="internal" x="155.44" y="150.89" incLanes=":J11_7_0 J01_J11_0 J01_J11_1" intLanes=":J11_1_0 :J11_1_1 :J11_3_0 :J11_9_0 :J11_9_1 :J11_11_0 :J11_12_0 :J11_13_0 :J11_13_1"/>
    <junction id=":J11_17_0" type="internal" x="144.56" y="149.11" incLanes=":J11_15_0 J21_J11_0 J21_J11_1" intLanes=":J11_1_0 :J11_1_1 :J11_3_0 :J11_4_0 :J11_5_0 :J11_5_1 :J11_9_0 :J11_9_1 :J11_11_0"/>
    <junction id=":J12_14_0" type="internal" x="149.11" y="303.56" incLanes=":J12_3_0 J11_J12_0 J11_J12_1" intLanes=":J12_5_0 :J12_6_0 :J12_7_0 :J12_8_0 :J12_8_1 :J12_12_0 :J12_13_0"/>
    <junction id=":J12_15_0" type="internal" x="150.89" y="296.44" incLanes=":J12_10_0 in_N1_0 in_N1_1" intLanes=":J12_0_0 :J12_1_0 :J12_1_1 :J12_5_0 :J12_6_0 :J12_12_0 :J12_13_0"/>
    <junction id=":J21_14_0" type="internal" x="303.56" y="150.89" incLanes=":J21_6_0 J11_J21_0 J11_J21_1" intLanes=":J21_1_0 :J21_2_0 :J21_8_0 :J21_9_0 :J21_10_0 :J21_11_0 :J21_11_1"/>
    <junction id=":J21_15_0" type="internal" x="296.44" y="149.11" incLanes=":J21_13_0 in_E1_0 in_E1_1" intLanes=":J21_1_0 :J21_2_0 :J21_3_0 :J21_4_0 :J21_4_1 :J21_8_0 :J21_9_0"/>

    <connection from="J00_J01" to="J01_J11" fromLane="0" toLane="0" via=":J01_7_0" dir="r" state="m"/>
    <connection from="J00_J01" to="J01_J02" fromLane="0" toLane="0" via=":J01_8_0" dir="s" state="m"/>
    <connection from="J00_J01" to="out_W1" fromLane="0" toLane="1" via=":J01_9_0" dir="l" state="m"/>
    <connection from="J00_J10" to="out_S1" fromLane="0" toLane="0" via=":J10_11_0" dir="r" state="m"/>
    <connection from="J00_J10" to="J10_J20" fromLane="0" toLane="0" via=":J10_12_0" dir="s" state="m"/>
    <connection from="J00_J10" to="J10_J11" fromLane="0" toLane="1" via=":J10_13_0" dir="l" state="m"/>
    <connection from="J01_J00" to="out_W0" fromLane="0" toLane="0" via=":J00_0_0" dir="r" state="M"/>
    <connection from="J01_J00" to="out_S0" fromLane="0" toLane="0" via=":J00_1_0" dir="s" state="="/>
    <connection from="J01_J00" to="J00_J10" fromLane="0" toLane="0" via=":J00_2_0" dir="l" state="="/>
    <connection from="J01_J02" to="J02_J12" fromLane="0" toLane="0" via=":J02_6_0" dir="r" state="M"/>
    <connection from="J01_J02" to="out_N0" fromLane="0" toLane="0" via=":J02_7_0" dir="s" state="="/>
    <connection from="J01_J02" to="out_W2" fromLane="0" toLane="0" via=":J02_8_0" dir="l" state="="/>
    <connection from="J01_J11" to="J11_J10" fromLane="0" toLane="0" via=":J11_12_0" dir="r" state="M"/>
    <connection from="J01_J11" to="J11_J21" fromLane="0" toLane="0" via=":J11_13_0" dir="s" state="M"/>
    <connection from="J01_J11" to="J11_J21" fromLane="1" toLane="1" via=":J11_13_1" dir="s" state="M"/>
    <connection from="J01_J11" to="J11_J12" fromLane="1" toLane="1" via=":J11_15_0" dir="l" state="m"/>
    <connection from="J02_J01" to="out_W1" fromLane="0" toLane="0" via=":J01_0_0" dir="r" state="m"/>
    <connection from="J02_J01" to="J01_J00" fromLane="0" toLane="0" via=":J01_1_0" dir="s" state="m"/>
    <connection from="J02_J01" to="J01_J11" fromLane="0" toLane="1" via=":J01_2_0" dir="l" state="m"/>
    <connection from="J02_J12" to="J12_J11" fromLane="0" toLane="0" via=":J12_11_0" dir="r" state="m"/>
    <connection from="J02_J12" to="J12_J22" fromLane="0" toLane="0" via=":J12_12_0" dir="s" state="m"/>
    <connection from="J02_J12" to="out_N1" fromLane="0" toLane="1" via=":J12_13_0" dir="l" state="m"/>
    <connection from="J10_J00" to="J00_J01" fromLane="0" toLane="0" via=":J00_3_0" dir="r" state="M"/>
    <connection from="J10_J00" to="out_W0" fromLane="0" toLane="0" via=":J00_4_0" dir="s" state="="/>
    <connection from="J10_J00" to="out_S0" fromLane="0" toLane="0" via=":J00_5_0" dir="l" state="="/>
    <connection from="J10_J11" to="J11_J21" fromLane="0" toLane="0" via=":J11_8_0" dir="r" state="m"/>
    <connection from="J10_J11" to="J11_J12" fromLane="0" toLane="0" via=":J11_9_0" dir="s" state="m"/>
    <connection from="J10_J11" to="J11_J12" fromLane="1" toLane="1" via=":J11_9_1" dir="s" state="m"/>
    <connection from="J10_J11" to="J11_J01" fromLane="1" toLane="1" via=":J11_11_0" dir="l" state="m"/>
    <connection from="J10_J20" to="out_S2" fromLane="0" toLane="0" via=":J20_9_0" dir="r" state="M"/>
    <connection from="J10_J20" to="out_E0" fromLane="0" toLane="0" via=":J20_10_0" dir="s" state="="/>
    <connection from="J10_J20" to="J20_J21" fromLane="0" toLane="0" via=":J20_11_0" dir="l" state="="/>
    <connection from="J11_J01" to="J01_J02" fromLane="0" toLane="0" via=":J01_3_0" dir="r" state="M"/>
    <connection from="J11_J01" to="out_W1" fromLane="0" toLane="0" via=":J01_4_0" dir="s" state="M"/>
    <connection from="J11_J01" to="out_W1" fromLane="1" toLane="1" via=":J01_4_1" dir="s" state="M"/>
    <connection from="J11_J01" to="J01_J00" fromLane="1" toLane="0" via=":J01_6_0" dir="l" state="m"/>
    <connection from="J11_J10" to="J10_J00" fromLane="0" toLane="0" via=":J10_0_0" dir="r" state="M"/>
    <connection from="J11_J10" to="out_S1" fromLane="0" toLane="0" via=":J10_1_0" dir="s" state="M"/>
    <connection from="J11_J10" to="out_S1" fromLane="1" toLane="1" via=":J10_1_1" dir="s" state="M"/>
    <connection from="J11_J10" to="J10_J20" fromLane="1" toLane="0" via=":J10_3_0" dir="l" state="m"/>
    <connection from="J11_J12" to="J12_J22" fromLane="0" toLane="0" via=":J12_7_0" dir="r" state="M"/>
    <connection from="J11_J12" to="out_N1" fromLane="0" toLane="0" via=":J12_8_0" dir="s" state="M"/>
    <connection from="J11_J12" to="out_N1" fromLane="1" toLane="1" via=":J12_8_1" dir="s" state="M"/>
    <connection from="J11_J12" to="J12_J02" fromLane="1" toLane="0" via=":J12_10_0" dir="l" state="m"/>
    <connection from="J11_J21" to="J21_J20" fromLane="0" toLane="0" via=":J21_10_0" dir="r" state="M"/>
    <connection from="J11_J21" to="out_E1" fromLane="0" toLane="0" via=":J21_11_0" dir="s" state="M"/>
    <connection from="J11_J21" to="out_E1" fromLane="1" toLane="1" via=":J21_11_1" dir="s" state="M"/>
    <connection from="J11_J21" to="J21_J22" fromLane="1" toLane="0" via=":J21_13_0" dir="l" state="m"/>
    <connection from="J12_J02" to="out_N0" fromLane="0" toLane="0" via=":J02_3_0" dir="r" state="M"/>
    <connection from="J12_J02" to="out_W2" fromLane="0" toLane="0" via=":J02_4_0" dir="s" state="="/>
    <connection from="J12_J02" to="J02_J01" fromLane="0" toLane="0" via=":J02_5_0" dir="l" state="="/>
    <connection from="J12_J11" to="J11_J01" fromLane="0" toLane="0" via=":J11_0_0" dir="r" state="m"/>
    <connection from="J12_J11" to="J11_J10" fromLane="0" toLane="0" via=":J11_1_0" dir="s" state="m"/>
    <connection from="J12_J11" to="J11_J10" fromLane="1" toLane="1" via=":J11_1_1" dir="s" state="m"/>
    <connection from="J12_J11" to="J11_J21" fromLane="1" toLane="1" via=":J11_3_0" dir="l" state="m"/>
    <connection from="J12_J22" to="J22_J21" fromLane="0" toLane="0" via=":J22_9_0" dir="r" state="M"/>
    <connection from="J12_J22" to="out_E2" fromLane="0" toLane="0" via=":J22_10_0" dir="s" state="="/>
    <connection from="J12_J22" to="out_N2" fromLane="0" toLane="0" via=":J22_11_0" dir="l" state="="/>
    <connection from="J20_J10" to="J10_J11" fromLane="0" toLane="0" via=":J10_4_0" dir="r" state="m"/>
    <connection from="J20_J10" to="J10_J00" fromLane="0" toLane="0" via=":J10_5_0" dir="s" state="m"/>
    <connection from="J20_J10" to="out_S1" fromLane="0" toLane="1" via=":J10_6_0" dir="l" state="m"/>
    <connection from="J20_J21" to="out_E1" fromLane="0" toLane="0" via=":J21_7_0" dir="r" state="m"/>
    <connection from="J20_J21" to="J21_J22" fromLane="0" toLane="0" via=":J21_8_0" dir="s" state="m"/>
    <connection from="J20_J21" to="J21_J11" fromLane="0" toLane="1" via=":J21_9_0" dir="l" state="m"/>
    <connection from="J21_J11" to="J11_J12" fromLane="0" toLane="0" via=":J11_4_0" dir="r" state="M"/>
    <connection from="J21_J11" to="J11_J01" fromLane="0" toLane="0" via=":J11_5_0" dir="s" state="M"/>
    <connection from="J21_J11" to="J11_J01" fromLane="1" toLane="1" via=":J11_5_1" dir="s" state="M"/>
    <connection from="J21_J11" to="J11_J10" fromLane="1" toLane="1" via=":J11_7_0" dir="l" state="m"/>
    <connection from="J21_J20" to="J20_J10" fromLane="0" toLane="0" via=":J20_0_0" dir="r" state="M"/>
    <connection from="J21_J20" to="out_S2" fromLane="0" toLane="0" via=":J20_1_0" dir="s" state="="/>
    <connection from="J21_J20" to="out_E0" fromLane="0" toLane="0" via=":J20_2_0" dir="l" state="="/>
    <connection from="J21_J22" to="out_E2" fromLane="0" toLane="0" via=":J22_6_0" dir="r" state="M"/>
    <connection from="J21_J22" to="out_N2" fromLane="0" toLane="0" via=":J22_7_0" dir="s" state="="/>
    <connection from="J21_J22" to="J22_J12" fromLane="0" toLane="0" via=":J22_8_0" dir="l" state="="/>
    <connection from="J22_J12" to="out_N1" fromLane="0" toLane="0" via=":J12_4_0" dir="r" state="m"/>
    <connection from="J22_J12" to="J12_J02" fromLane="0" toLane="0" via=":J12_5_0" dir="s" state="m"/>
    <connection from="J22_J12" to="J12_J11" fromLane="0" toLane="1" via=":J12_6_0" dir="l" state="m"/>
    <connection from="J22_J21" to="J21_J11" fromLane="0" toLane="0" via=":J21_0_0" dir="r" state="m"/>
    <connection from="J22_J21" to="J21_J20" fromLane="0" toLane="0" via=":J21_1_0" dir="s" state="m"/>
    <connection from="J22_J21" to="out_E1" fromLane="0" toLane="1" via=":J21_2_0" dir="l" state="m"/>
    <connection from="in_E0" to="J20_J21" fromLane="0" toLane="0" via=":J20_3_0" dir="r" state="M"/>
    <connection from="in_E0" to="J20_J10" fromLane="0" toLane="0" via=":J20_4_0" dir="s" state="="/>
    <connection from="in_E0" to="out_S2" fromLane="0" toLane="0" via=":J20_5_0" dir="l" state="="/>
    <connection from="in_E1" to="J21_J22" fromLane="0" toLane="0" via=":J21_3_0" dir="r" state="M"/>
    <connection from="in_E1" to="J21_J11" fromLane="0" toLane="0" via=":J21_4_0" dir="s" state="M"/>
    <connection from="in_E1" to="J21_J11" fromLane="1" toLane="1" via=":J21_4_1" dir="s" state="M"/>
    <connection from="in_E1" to="J21_J20" fromLane="1" toLane="0" via=":J21_6_0" dir="l" state="m"/>
    <connection from="in_E2" to="out_N2" fromLane="0" toLane="0" via=":J22_3_0" dir="r" state="M"/>
    <connection from="in_E2" to="J22_J12" fromLane="0" toLane="0" via=":J22_4_0" dir="s" state="="/>
    <connection from="in_E2" to="J22_J21" fromLane="0" toLane="0" via=":J22_5_0" dir="l" state="="/>
    <connection from="in_N0" to="out_W2" fromLane="0" toLane="0" via=":J02_0_0" dir="r" state="M"/>
    <connection from="in_N0" to="J02_J01" fromLane="0" toLane="0" via=":J02_1_0" dir="s" state="="/>
    <connection from="in_N0" to="J02_J12" fromLane="0" toLane="0" via=":J02_2_0" dir="l" state="="/>
    <connection from="in_N1" to="J12_J02" fromLane="0" toLane="0" via=":J12_0_0" dir="r" state="M"/>
    <connection from="in_N1" to="J12_J11" fromLane="0" toLane="0" via=":J12_1_0" dir="s" state="M"/>
    <connection from="in_N1" to="J12_J11" fromLane="1" toLane="1" via=":J12_1_1" dir="s" state="M"/>
    <connection from="in_N1" to="J12_J22" fromLane="1" toLane="0" via=":J12_3_0" dir="l" state="m"/>
    <connection from="in_N2" to="J22_J12" fromLane="0" toLane="0" via=":J22_0_0" dir="r" state="M"/>
    <connection from="in_N2" to="J22_J21" fromLane="0" toLane="0" via=":J22_1_0" dir="s" state="="/>
    <connection from="in_N2" to="out_E2" fromLane="0" toLane="0" via=":J22_2_0" dir="l" state="="/>
    <connection from="in_S0" to="J00_J10" fromLane="0" toLane="0" via=":J00_6_0" dir="r" state="M"/>
    <connection from="in_S0" to="J00_J01" fromLane="0" toLane="0" via=":J00_7_0" dir="s" state="="/>
    <connection from="in_S0" to="out_W0" fromLane="0" toLane="0" via=":J00_8_0" dir="l" state="="/>
    <connection from="in_S1" to="J10_J20" fromLane="0" toLane="0" via=":J10_7_0" dir="r" state="M"/>
    <connection from="in_S1" to="J10_J11" fromLane="0" toLane="0" via=":J10_8_0" dir="s" state="M"/>
    <connection from="in_S1" to="J10_J11" fromLane="1" toLane="1" via=":J10_8_1" dir="s" state="M"/>
    <connection from="in_S1" to="J10_J00" fromLane="1" toLane="0" via=":J10_10_0" dir="l" state="m"/>
    <connection from="in_S2" to="out_E0" fromLane="0" toLane="0" via=":J20_6_0" dir="r" state="M"/>
    <connection from="in_S2" to="J20_J21" fromLane="0" toLane="0" via=":J20_7_0" dir="s" state="="/>
    <connection from="in_S2" to="J20_J10" fromLane="0" toLane="0" via=":J20_8_0" dir="l" state="="/>
    <connection from="in_W0" to="out_S0" fromLane="0" toLane="0" via=":J00_9_0" dir="r" state="M"/>
    <connection from="in_W0" to="J00_J10" fromLane="0" toLane="0" via=":J00_10_0" dir="s" state="="/>
    <connection from="in_W0" to="J00_J01" fromLane="0" toLane="0" via=":J00_11_0" dir="l" state="="/>
    <connection from="in_W1" to="J01_J00" fromLane="0" toLane="0" via=":J01_10_0" dir="r" state="M"/>
    <connection from="in_W1" to="J01_J11" fromLane="0" toLane="0" via=":J01_11_0" dir="s" state="M"/>
    <connection from="in_W1" to="J01_J11" fromLane="1" toLane="1" via=":J01_11_1" dir="s" state="M"/>
    <connection from="in_W1" to="J01_J02" fromLane="1" toLane="0" via=":J01_13_0" dir="l" state="m"/>
    <connection from="in_W2" to="J02_J01" fromLane="0" toLane="0" via=":J02_9_0" dir="r" state="M"/>
    <connection from="in_W2" to="J02_J12" fromLane="0" toLane="0" via=":J02_10_0" dir="s" state="="/>
    <connection from="in_W2" to="out_N0" fromLane="0" toLane="0" via=":J02_11_0" dir="l" state="="/>

    <connection from=":J00_0" to="out_W0" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":J00_1" to="out_S0" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":J00_2" to="J00_J10" fromLane="0" toLane="0" dir="l" state="M"/>
    <connection from=":J00_3" to="J00_J01" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":J00_4" to="out_W0" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":J00_5" to="out_S0" fromLane="0" toLane="0" dir="l" state="M"/>
    <connection from=":J00_6" to="J00_J10" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":J00_7" to="J00_J01" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":J00_8" to="out_W0" fromLane="0" toLane="0" dir="l" state="M"/>
    <connection from=":J00_9" to="out_S0" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":J00_10" to="J00_J10" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":J00_11" to="J00_J01" fromLane="0" toLane="0" dir="l" state="M"/>
    <connection from=":J01_0" to="out_W1" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":J01_1" to="J01_J00" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":J01_2" to="J01_J11" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":J01_3" to="J01_J02" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":J01_4" to="out_W1" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":J01_4" to="out_W1" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":J01_6" to="J01_J00" fromLane="0" toLane="0" via=":J01_14_0" dir="l" state="m"/>
    <connection from=":J01_14" to="J01_J00" fromLane="0" toLane="0" dir="l" state="M"/>
    <connection from=":J01_7" to="J01_J11" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":J01_8" to="J01_J02" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":J01_9" to="out_W1" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":J01_10" to="J01_J00" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":J01_11" to="J01_J11" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":J01_11" to="J01_J11" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":J01_13" to="J01_J02" fromLane="0" toLane="0" via=":J01_15_0" dir="l" state="m"/>
    <connection from=":J01_15" to="J01_J02" fromLane="0" toLane="0" dir="l" state="M"/>
    <connection from=":J02_0" to="out_W2" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":J02_1" to="J02_J01" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":J02_2" to="J02_J12" fromLane="0" toLane="0" dir="l" state="M"/>
    <connection from=":J02_3" to="out_N0" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":J02_4" to="out_W2" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":J02_5" to="J02_J01" fromLane="0" toLane="0" dir="l" state="M"/>
    <connection from=":J02_6" to="J02_J12" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":J02_7" to="out_N0" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":J02_8" to="out_W2" fromLane="0" toLane="0" dir="l" state="M"/>
    <connection from=":J02_9" to="J02_J01" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":J02_10" to="J02_J12" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":J02_11" to="out_N0" fromLane="0" toLane="0" dir="l" state="M"/>
    <connection from=":J10_0" to="J10_J00" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":J10_1" to="out_S1" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":J10_1" to="out_S1" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":J10_3" to="J10_J20" fromLane="0" toLane="0" via=":J10_14_0" dir="l" state="m"/>
    <connection from=":J10_14" to="J10_J20" fromLane="0" toLane="0" dir="l" state="M"/>
    <connection from=":J10_4" to="J10_J11" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":J10_5" to="J10_J00" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":J10_6" to="out_S1" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":J10_7" to="J10_J20" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":J10_8" to="J10_J11" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":J10_8" to="J10_J11" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":J10_10" to="J10_J00" fromLane="0" toLane="0" via=":J10_15_0" dir="l" state="m"/>
    <connection from=":J10_15" to="J10_J00" fromLane="0" toLane="0" dir="l" state="M"/>
    <connection from=":J10_11" to="out_S1" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":J10_12" to="J10_J20" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":J10_13" to="J10_J11" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":J11_0" to="J11_J01" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":J11_1" to="J11_J10" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":J11_1" to="J11_J10" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":J11_3" to="J11_J21" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":J11_4" to="J11_J12" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":J11_5" to="J11_J01" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":J11_5" to="J11_J01" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":J11_7" to="J11_J10" fromLane="0" toLane="1" via=":J11_16_0" dir="l" state="m"/>
    <connection from=":J11_16" to="J11_J10" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":J11_8" to="J11_J21" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":J11_9" to="J11_J12" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":J11_9" to="J11_J12" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":J11_11" to="J11_J01" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":J11_12" to="J11_J10" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":J11_13" to="J11_J21" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":J11_13" to="J11_J21" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":J11_15" to="J11_J12" fromLane="0" toLane="1" via=":J11_17_0" dir="l" state="m"/>
    <connection from=":J11_17" to="J11_J12" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":J12_0" to="J12_J02" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":J12_1" to="J12_J11" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":J12_1" to="J12_J11" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":J12_3" to="J12_J22" fromLane="0" toLane="0" via=":J12_14_0" dir="l" state="m"/>
    <connection from=":J12_14" to="J12_J22" fromLane="0" toLane="0" dir="l" state="M"/>
    <connection from=":J12_4" to="out_N1" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":J12_5" to="J12_J02" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":J12_6" to="J12_J11" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":J12_7" to="J12_J22" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":J12_8" to="out_N1" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":J12_8" to="out_N1" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":J12_10" to="J12_J02" fromLane="0" toLane="0" via=":J12_15_0" dir="l" state="m"/>
    <connection from=":J12_15" to="J12_J02" fromLane="0" toLane="0" dir="l" state="M"/>
    <connection from=":J12_11" to="J12_J11" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":J12_12" to="J12_J22" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":J12_13" to="out_N1" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":J20_0" to="J20_J10" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":J20_1" to="out_S2" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":J20_2" to="out_E0" fromLane="0" toLane="0" dir="l" state="M"/>
    <connection from=":J20_3" to="J20_J21" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":J20_4" to="J20_J10" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":J20_5" to="out_S2" fromLane="0" toLane="0" dir="l" state="M"/>
    <connection from=":J20_6" to="out_E0" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":J20_7" to="J20_J21" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":J20_8" to="J20_J10" fromLane="0" toLane="0" dir="l" state="M"/>
    <connection from=":J20_9" to="out_S2" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":J20_10" to="out_E0" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":J20_11" to="J20_J21" fromLane="0" toLane="0" dir="l" state="M"/>
    <connection from=":J21_0" to="J21_J11" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":J21_1" to="J21_J20" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":J21_2" to="out_E1" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":J21_3" to="J21_J22" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":J21_4" to="J21_J11" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":J21_4" to="J21_J11" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":J21_6" to="J21_J20" fromLane="0" toLane="0" via=":J21_14_0" dir="l" state="m"/>
    <connection from=":J21_14" to="J21_J20" fromLane="0" toLane="0" dir="l" state="M"/>
    <connection from=":J21_7" to="out_E1" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":J21_8" to="J21_J22" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":J21_9" to="J21_J11" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":J21_10" to="J21_J20" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":J21_11" to="out_E1" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":J21_11" to="out_E1" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":J21_13" to="J21_J22" fromLane="0" toLane="0" via=":J21_15_0" dir="l" state="m"/>
    <connection from=":J21_15" to="J21_J22" fromLane="0" toLane="0" dir="l" state="M"/>
    <connection from=":J22_0" to="J22_J12" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":J22_1" to="J22_J21" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":J22_2" to="out_E2" fromLane="0" toLane="0" dir="l" state="M"/>
    <connection from=":J22_3" to="out_N2" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":J22_4" to="J22_J12" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":J22_5" to="J22_J21" fromLane="0" toLane="0" dir="l" state="M"/>
    <connection from=":J22_6" to="out_E2" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":J22_7" to="out_N2" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":J22_8" to="J22_J12" fromLane="0" toLane="0" dir="l" state="M"/>
    <connection from=":J22_9" to="J22_J21" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":J22_10" to="out_E2" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":J22_11" to="out_N2" fromLane="0" toLane="0" dir="l" state="M"/>

</net>
