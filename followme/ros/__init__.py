"""rospy adapters: one module per node (a class + ``main()``), plus shared helpers."""
