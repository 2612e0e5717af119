<!-- A straight 4 km two-lane road along +x in four 1 km edges (docs/SUMO.md: one long edge slows SUMO's sublane model). -->
<nodes>
  <node id="n0" x="0" y="0"/>
  <node id="n1" x="1000" y="0"/>
  <node id="n2" x="2000" y="0"/>
  <node id="n3" x="3000" y="0"/>
  <node id="n4" x="4000" y="0"/>
</nodes>
