<!-- Lane 0: the origin lane (right), lane 1: the target lane; 3.5 m wide, 60 m/s limit (the drivers' own speeds bound them). -->
<edges>
  <edge id="e0" from="n0" to="n1" numLanes="2" speed="60" width="3.5"/>
  <edge id="e1" from="n1" to="n2" numLanes="2" speed="60" width="3.5"/>
  <edge id="e2" from="n2" to="n3" numLanes="2" speed="60" width="3.5"/>
  <edge id="e3" from="n3" to="n4" numLanes="2" speed="60" width="3.5"/>
</edges>
