# A world for the scenario parser tests: the parser only checks that the file exists, so this is
# the smallest world in the drivers/sim format (a floor-mounted Panda and a table).
gravity: [0, 0, -9.81]
assemblies:
  - urdf: ../../../../fixtures/urdf/panda_ft_hand.urdf
objects:
  - name: table
    shape: box
    size: [0.6, 0.8, 0.04]
    xyz: [0.65, 0, 0.20]
