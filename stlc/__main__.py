from stlc.cli import main

main()
