<!-- SUMO's own traffic for scenario_sumo_native.yaml (SUMO time 0 = the start; t0 = 60 s):
     the target lane (lane 1) filled by alternating AV (IDM at drivers.yaml's AV values) and HV
     (Krauss, deterministic) flows at 25 m/s from the road's start, one vehicle every 2.4 s, on
     after t0 (they keep their lane: lc* 0); two vehicles standing on lane 0 at 1.5 km; "ego", which becomes AV_LC at t0, enters
     lane 0 at 40 s at 20 m/s. The vType id's prefix gives the role: av* AV, else HV. -->
<routes>
  <vType id="av" lcStrategic="-1" lcSpeedGain="0" lcKeepRight="0" lcCooperative="0" carFollowModel="IDM" accel="0.73" decel="1.67" tau="1.6" minGap="2" delta="4" maxSpeed="31" length="5" width="2" emergencyDecel="9" speedDev="0"/>
  <vType id="hv" lcStrategic="-1" lcSpeedGain="0" lcKeepRight="0" lcCooperative="0" carFollowModel="Krauss" accel="2.0" decel="4.0" tau="1.5" minGap="3" sigma="0" maxSpeed="33" length="5" width="2" emergencyDecel="9" speedDev="0"/>
  <vType id="av_ego" carFollowModel="IDM" accel="0.73" decel="1.67" tau="1.6" minGap="2" delta="4" maxSpeed="31" length="5" width="2" emergencyDecel="9" speedDev="0"/>
  <vType id="wreck" length="5" width="2" speedDev="0"/>
  <route id="road" edges="e0 e1 e2 e3"/>
  <vehicle id="wreck0" type="wreck" route="road" depart="0" departLane="0" departPos="1505.5" departSpeed="0">
    <stop lane="e1_0" endPos="505.5" duration="100000"/>
  </vehicle>
  <vehicle id="wreck1" type="wreck" route="road" depart="0" departLane="0" departPos="1500" departSpeed="0">
    <stop lane="e1_0" endPos="500" duration="100000"/>
  </vehicle>
  <flow id="av" type="av" route="road" begin="0" end="80" period="4.8" departLane="1" departSpeed="25"/>
  <flow id="hv" type="hv" route="road" begin="2.4" end="80" period="4.8" departLane="1" departSpeed="25"/>
  <vehicle id="ego" type="av_ego" route="road" depart="40" departLane="0" departPos="0" departSpeed="20"/>
</routes>
