from auvform.cli import main

main()
